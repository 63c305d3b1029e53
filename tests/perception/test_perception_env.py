"""Perception on the real simulator scenes (sim.make_env), rendered headless."""

import json

import mujoco
import numpy as np
import pytest
import trimesh

from perception import ObjectNotFoundError, PerceptionConfig, backproject, perceive_env
from perception.segment import ClassicalSegmenter, SegmentConfig
from perception.view import View
from vls.cli import main as vls_main

sim = pytest.importorskip("sim")


@pytest.fixture(scope="module")
def env():
    e = sim.make_env("place_cube", "distractor", seed=1)
    yield e
    e.close()


@pytest.fixture(scope="module")
def front(env):
    return env.render("front", 320, 240), env.camera("front", 320, 240)


def _dist(env, name, pts):
    return np.abs(trimesh.proximity.closest_point(env.object_mesh(name), pts)[1])


def test_backprojected_pixels_lie_on_the_true_object_surfaces(env, front):
    frame, cam = front
    for name in env.objects:
        ids = [g for g, o in env.geom_to_object.items() if o == name]
        mask = np.isin(frame["seg"], ids)
        pts = backproject(frame["depth"], cam.K, cam.T_world_cam, mask=mask)
        assert len(pts) > 30, name
        assert _dist(env, name, pts).max() < 1e-3, name
    # the table top is the plane z = 0
    table = [g for g, o in env.geom_to_object.items() if o == "table"]
    pts = backproject(frame["depth"], cam.K, cam.T_world_cam, mask=np.isin(frame["seg"], table))
    assert np.abs(pts[:, 2]).max() < 1e-3


def test_classical_masks_agree_with_the_simulator(env, front):
    frame, cam = front
    view = View("front", frame["rgb"], frame["depth"], cam.K, cam.T_world_cam, frame["seg"], 3.0)
    bounds = np.asarray(env.workspace_bounds)
    masks = ClassicalSegmenter(SegmentConfig(name="classical"), workspace=bounds).segment(view, list(env.objects))
    assert set(masks) == set(env.objects)
    for name, m in masks.items():
        truth = np.isin(frame["seg"], [g for g, o in env.geom_to_object.items() if o == name])
        iou = (m & truth).sum() / (m | truth).sum()
        assert iou > 0.7, (name, iou)


@pytest.mark.parametrize("segmenter", ["oracle", "classical"])
def test_perceive_env_covers_every_object_within_1cm(env, segmenter):
    cfg = PerceptionConfig(segmentation=SegmentConfig(name=segmenter))
    kp, frames = perceive_env(env, cfg)
    assert list(kp.objects) == list(env.objects)  # every object, in slot order
    assert kp.objects["red cube"] == "red_cube"
    for x, label in zip(kp.xyz, kp.labels, strict=True):
        assert _dist(env, label, x[None])[0] < 0.01, label
    h, w = frames["front"]["depth"].shape
    assert ((kp.pixels >= 0) & (kp.pixels < [w, h])).all()


@pytest.mark.parametrize("perturbation", ["none", "position"])
def test_object_centres_lie_within_1cm_of_the_true_centres(perturbation):
    # keypoints sit on the faces the front camera sees (a cube's ~2.6 cm from its centre); the
    # estimated centres are what a grasp and a place aim at
    for seed in (1000, 1001, 1002):
        e = sim.make_env("place_cube", perturbation, seed)
        kp, _ = perceive_env(e, PerceptionConfig())
        assert set(kp.centres) == set(kp.objects)
        for name, centre in kp.centres.items():
            true = e.object_position(name)
            assert np.linalg.norm(centre - true) < 0.012, (seed, name, centre - true)
            if name.endswith("cube"):
                assert np.linalg.norm(kp.xyz[kp.indices(name)].mean(axis=0) - true) > 0.015
        e.close()


def test_front_and_wrist_fusion(env):
    cfg = PerceptionConfig(cameras=["front", "wrist"], merge_radius=0.0)
    kp, frames = perceive_env(env, cfg, objects=["red cube", "green plate"])
    assert set(frames) == {"front", "wrist"} and kp.camera == "front"
    assert kp.labels.count("red cube") == 5
    for x, label in zip(kp.xyz, kp.labels, strict=True):
        assert _dist(env, label, x[None])[0] < 0.01


def test_unknown_object_name(env):
    with pytest.raises(ObjectNotFoundError, match="no object named \\['purple teapot'\\]"):
        perceive_env(env, PerceptionConfig(), objects=["purple teapot"])


def test_vls_perceive_writes_its_files_and_the_scene_rebuilds(tmp_path, capsys):
    out = tmp_path / "p"
    rc = vls_main(["perceive", "--task", "touch_cube", "--perturbation", "position", "--seed", "3",
                   "--segmenter", "classical", "--out", str(out)])
    assert rc == 0
    assert {"keypoints.json", "annotated.png", "scene.xml", "state.json", "config.yaml"} <= {
        p.name for p in out.iterdir()}
    doc = json.loads((out / "keypoints.json").read_text())
    assert set(doc) == {"keypoints", "labels", "pixels", "objects", "centres", "extents"}
    assert set(doc["labels"]) == set(doc["objects"]) == set(doc["centres"]) == set(doc["extents"]) == {
        "red cube", "green cube", "blue cube"}
    assert all(0.02 < max(e[:2]) < 0.08 for e in doc["extents"].values())  # cubes fit the hand
    assert "red cube" in capsys.readouterr().out
    # scene.xml + state.json rebuild the scene: object bodies land where the env had them
    env = sim.make_env("touch_cube", "position", seed=3)
    model = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    data = mujoco.MjData(model)
    data.qpos[:] = json.loads((out / "state.json").read_text())["qpos"]
    mujoco.mj_forward(model, data)
    for name, body in env.objects.items():
        np.testing.assert_allclose(data.body(body).xpos, env.data.body(body).xpos, atol=1e-6)
        kps = np.array([k for k, lab in zip(doc["keypoints"], doc["labels"], strict=True) if lab == name])
        assert np.linalg.norm(kps - env.data.body(body).xpos, axis=1).max() < 0.04
    env.close()


def test_vls_perceive_bad_object_is_a_clean_error(tmp_path, capsys):
    rc = vls_main(["perceive", "--task", "touch_cube", "--seed", "0", "--objects", "teapot",
                   "--out", str(tmp_path / "q")])
    assert rc == 2
    assert "no object named ['teapot']" in capsys.readouterr().err

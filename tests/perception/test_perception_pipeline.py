import logging

import numpy as np
import pytest
from conftest import Box, box_distance, default_boxes, look_at, raycast

from perception import Keypoints, PerceptionConfig, perceive
from perception.errors import EmptyDepthError, NoTableError, ObjectNotFoundError, PerceptionError
from perception.segment import SegmentConfig
from vls.config import build_config, to_dict

WIDE = [[-1.0, 1.0], [-1.0, 1.0], [-0.05, 1.0]]  # the synthetic table is centred at the origin


def _cfg(segmenter="oracle", **kw) -> PerceptionConfig:
    kw.setdefault("workspace_bounds", WIDE)
    return PerceptionConfig(segmentation=SegmentConfig(name=segmenter), **kw)


def _run(scene, segmenter="oracle", names=None, **kw) -> Keypoints:
    frames, cams, g2o, boxes = scene
    names = names or [b.name for b in boxes]
    return perceive(frames, cams, _cfg(segmenter, **kw), objects=names, geom_to_object=g2o)


@pytest.mark.parametrize("segmenter", ["oracle", "classical"])
def test_keypoints_on_their_objects_with_every_object_covered(scene, segmenter):
    _, _, _, boxes = scene
    kp = _run(scene, segmenter)
    by_name = {b.name: b for b in boxes}
    assert set(kp.labels) == set(by_name)
    assert list(kp.objects) == [b.name for b in boxes]
    assert kp.xyz.shape == (len(kp), 3) and kp.pixels.shape == (len(kp), 2)
    for x, label in zip(kp.xyz, kp.labels, strict=True):
        assert box_distance(x[None], by_name[label])[0] < 1e-5, label
    # a 4 cm cube's keypoints merge to one under the 5 cm merge radius; a 2 cm radius leaves
    # the 12 cm plate several
    counts = {n: kp.labels.count(n) for n in by_name}
    assert counts["red cube"] == counts["blue cube"] == 1
    fine = _run(scene, segmenter, merge_radius=0.02)
    assert fine.labels.count("green plate") >= 2


def test_ordering_follows_object_order_then_position(scene):
    kp = _run(scene)
    names = list(kp.objects)
    obj = [names.index(label) for label in kp.labels]
    assert obj == sorted(obj)
    for n in names:
        xs = kp.xyz[kp.indices(n), 0]
        assert np.all(np.diff(xs) >= -1e-4)
    # reversed request order reverses the object blocks
    rev = _run(scene, names=names[::-1])
    assert rev.labels[0] == names[-1]
    assert sorted(map(tuple, rev.xyz.round(6))) == sorted(map(tuple, kp.xyz.round(6)))


@pytest.mark.parametrize("segmenter", ["oracle", "classical"])
def test_same_seed_same_keypoints(scene, segmenter):
    a, b = _run(scene, segmenter, seed=3), _run(scene, segmenter, seed=3)
    np.testing.assert_array_equal(a.xyz, b.xyz)
    assert a.labels == b.labels


def test_merge_radius_zero_keeps_k_per_object(scene):
    kp = _run(scene, merge_radius=0.0)
    assert all(kp.labels.count(n) == 5 for n in kp.objects)
    kp1 = _run(scene, merge_radius=0.0, keypoints_per_object=1)
    assert len(kp1) == 3


def test_pixels_project_back_to_the_keypoints(scene):
    frames, cams, _, _ = scene
    kp = _run(scene)
    cam = cams["front"]
    depth = frames["front"]["depth"]
    for (u, v), x in zip(kp.pixels, kp.xyz, strict=True):
        z = depth[v, u]
        ray = np.array([(u - cam.K[0, 2]) / cam.K[0, 0], (v - cam.K[1, 2]) / cam.K[1, 1], 1.0]) * z
        p = cam.T_world_cam[:3, :3] @ ray + cam.T_world_cam[:3, 3]
        np.testing.assert_allclose(p, x, atol=1e-5)


def test_to_json_document(scene):
    doc = _run(scene).to_json()
    assert set(doc) == {"keypoints", "labels", "pixels", "objects", "centres", "extents"}
    assert len(doc["keypoints"]) == len(doc["labels"]) == len(doc["pixels"])
    assert doc["objects"] == {"red cube": "red cube", "blue cube": "blue cube", "green plate": "green plate"}
    for key in ("centres", "extents"):
        assert set(doc[key]) == set(doc["objects"]) and all(len(c) == 3 for c in doc[key].values())


def test_nan_depth_pixels_are_skipped(scene):
    frames, cams, g2o, boxes = scene
    frame = dict(frames["front"])
    depth = frame["depth"].copy()
    rng = np.random.default_rng(0)
    depth[rng.random(depth.shape) < 0.1] = np.nan
    frame["depth"] = depth
    for seg in ("oracle", "classical"):
        kp = perceive({"front": frame}, cams, _cfg(seg), objects=[b.name for b in boxes], geom_to_object=g2o)
        assert np.isfinite(kp.xyz).all() and set(kp.labels) == {b.name for b in boxes}


def test_empty_and_all_invalid_depth_raise_empty_depth(scene):
    frames, cams, g2o, _ = scene
    f = frames["front"]
    nan = {"rgb": f["rgb"], "depth": np.full(f["depth"].shape, np.nan, np.float32), "seg": f["seg"]}
    with pytest.raises(EmptyDepthError, match="no valid depth pixel"):
        perceive({"front": nan}, cams, _cfg(), objects=["red cube"], geom_to_object=g2o)
    empty = {"rgb": np.zeros((0, 0, 3), np.uint8), "depth": np.zeros((0, 0), np.float32)}
    with pytest.raises(EmptyDepthError, match="empty"):
        perceive({"front": empty}, cams, _cfg(), objects=["red cube"], geom_to_object=g2o)


def test_missing_object_error_or_documented_empty_result(scene, caplog):
    frames, cams, g2o, _ = scene
    # a known object hidden from view: erase it from the render
    f = dict(frames["front"])
    f["seg"] = np.where(f["seg"] == 1, 0, f["seg"])
    with pytest.raises(ObjectNotFoundError, match="no keypoints for \\['red cube'\\]") as err:
        perceive({"front": f}, cams, _cfg(), objects=["red cube", "blue cube"], geom_to_object=g2o)
    assert err.value.names == ("red cube",)
    with caplog.at_level(logging.WARNING, logger="perception"):
        kp = perceive({"front": f}, cams, _cfg(on_missing="warn"), objects=["red cube", "blue cube"],
                      geom_to_object=g2o)
    assert set(kp.labels) == {"blue cube"} and "red cube" in kp.missing
    assert "red cube" not in kp.objects and "no keypoints" in caplog.text


def test_unknown_object_name_is_specific_for_both_segmenters(scene):
    with pytest.raises(ObjectNotFoundError, match="no object named"):
        _run(scene, names=["teapot"])
    with pytest.raises(ObjectNotFoundError, match="cannot ground"):
        _run(scene, "classical", names=["teapot"])
    with pytest.raises(ObjectNotFoundError, match="no keypoints for \\['yellow cube'\\]"):
        _run(scene, "classical", names=["yellow cube"])


def test_camera_that_sees_no_table(scene):
    cam = look_at((0.0, 0.0, 0.3), (1.0, 0.0, 0.3), width=64, height=48)
    frame, _ = raycast(cam, [Box("red wall", (0.5, 0.0, 0.3), (0.01, 2.0, 2.0), (220, 30, 25))],
                       table_half=(0.0, 0.0))
    with pytest.raises(NoTableError):
        perceive({"front": frame}, {"front": cam}, _cfg("classical"), objects=["red cube"])


def test_workspace_bounds_filter(scene):
    kp = _run(scene, on_missing="warn", workspace_bounds=[[-1.0, 1.0], [-0.05, 1.0], [-0.05, 1.0]])
    assert "red cube" in kp.missing and "workspace_bounds" in kp.missing["red cube"]  # red cube at y=-0.12


def test_fusing_two_cameras(scene):
    frames, cams, g2o, boxes = scene
    top = look_at((0.05, 0.0, 0.8), (0.0, 0.001, 0.0), width=120, height=120)
    frames = dict(frames, top=raycast(top, boxes)[0])
    cams = dict(cams, top=top)
    kp = perceive(frames, cams, _cfg(merge_radius=0.0), objects=[b.name for b in boxes], geom_to_object=g2o)
    assert kp.camera == "front" and len(kp) == 15
    by_name = {b.name: b for b in boxes}
    for x, label in zip(kp.xyz, kp.labels, strict=True):
        assert box_distance(x[None], by_name[label])[0] < 1e-5
    # a top-only camera list still works, pixels then refer to it
    only_top = perceive({"top": frames["top"]}, cams, _cfg(), objects=["green plate"], geom_to_object=g2o)
    assert only_top.camera == "top" and (only_top.pixels >= 0).all()


def test_bad_frames_raise_perception_errors(scene):
    frames, cams, g2o, _ = scene
    with pytest.raises(PerceptionError, match="no camera parameters"):
        perceive(frames, {}, _cfg(), objects=["red cube"], geom_to_object=g2o)
    with pytest.raises(PerceptionError, match="lacks \\['depth'\\]"):
        perceive({"front": {"rgb": frames["front"]["rgb"]}}, cams, _cfg(), objects=["red cube"],
                 geom_to_object=g2o)
    with pytest.raises(PerceptionError, match="distinct"):
        perceive(frames, cams, _cfg(), objects=["red cube", "red cube"], geom_to_object=g2o)


def test_config_validation_and_round_trip():
    cfg = build_config(PerceptionConfig, overrides=["segmentation.name=classical", "merge_radius=0.03",
                                                    "segmentation.classical.flat_height=0.02"])
    assert cfg.segmentation.name == "classical" and cfg.merge_radius == 0.03
    assert cfg.segmentation.classical.flat_height == 0.02
    again = build_config(PerceptionConfig, base=to_dict(cfg))
    assert to_dict(again) == to_dict(cfg)
    for bad in (["workspace_bounds=[[1, 0], [0, 1], [0, 1]]"], ["cameras=[]"], ["on_missing=maybe"],
                ["segmentation.name=magic"], ["features.name=clip"], ["keypoints_per_object=0"]):
        with pytest.raises(ValueError):
            build_config(PerceptionConfig, overrides=bad)


def test_default_boxes_give_distinct_geometry():
    frame, _ = raycast(look_at((0.75, 0.0, 0.55), (0, 0, 0)), default_boxes())
    assert {0, 1, 2, 3} <= set(np.unique(frame["seg"]).tolist())  # table + three objects visible

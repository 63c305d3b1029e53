"""Cameras (OpenCV convention) and rendering: round trips on rendered depth, GL vs ray casting."""

import mujoco
import numpy as np
import pytest

from perception.backproject import _lift as lift
from perception.backproject import project
from sim import make_env
from sim import render as render_mod
from sim.render import RenderBackendError, SceneRenderer, render_raycast


@pytest.fixture(scope="module")
def env():
    e = make_env("place_cube", perturbation="distractor", seed=5)
    try:
        e._renderer = SceneRenderer(e.model, backend="gl")
        e.render("front", 64, 48)
    except RenderBackendError as err:
        pytest.skip(str(err))
    yield e
    e.close()


def test_project_backproject_round_trip_is_exact(env):
    cam = env.camera("front", 320, 240)
    pts = np.random.default_rng(0).uniform([0.3, -0.3, 0.0], [0.7, 0.3, 0.2], size=(50, 3))
    uv, z = project(pts, cam.K, cam.T_world_cam, return_depth=True)
    np.testing.assert_allclose(lift(uv[:, 0], uv[:, 1], z, cam.K, cam.T_world_cam), pts, atol=1e-12)
    assert np.allclose(cam.T_world_cam[:3, :3] @ cam.T_world_cam[:3, :3].T, np.eye(3))
    # OpenCV: the optical axis (+z) points from the camera towards the workspace
    assert (cam.T_world_cam[:3, 2] @ (np.array([0.5, 0, 0]) - cam.position)) > 0


@pytest.mark.parametrize("camera", ["front", "wrist"])
def test_rendered_depth_backprojects_onto_true_surfaces(env, camera):
    out = env.render(camera, 320, 240)
    assert out["rgb"].shape == (240, 320, 3) and out["rgb"].dtype == np.uint8
    assert out["depth"].dtype == np.float32 and out["seg"].dtype == np.int32
    cam = env.camera(camera, 320, 240)
    depth, seg = out["depth"], out["seg"]
    uv = cam.pixel_grid()
    pts = lift(uv[:, 0], uv[:, 1], depth.ravel(), cam.K, cam.T_world_cam).reshape(240, 320, 3)
    # pixel -> world -> pixel is the identity on every pixel that saw something
    hit = seg >= 0
    uv_back = project(pts[hit], cam.K, cam.T_world_cam)
    np.testing.assert_allclose(uv_back, uv.reshape(240, 320, 2)[hit], atol=1e-6)
    # the table is the plane z = 0; cube tops are at z = 0.04
    table = np.array([env.geom_to_object.get(int(g)) == "table" for g in seg.ravel()]).reshape(seg.shape)
    assert table.sum() > 1000
    assert np.abs(pts[table][:, 2]).max() < 2e-3
    assert np.median(np.abs(pts[table][:, 2])) < 5e-4
    seen = 0
    for name in env.objects:
        ids = [g for g, o in env.geom_to_object.items() if o == name]
        mask = np.isin(seg, ids)
        if mask.sum() < 5:
            continue
        surface = env.object_mesh(name)
        _, dist, _ = surface.nearest.on_surface(pts[mask])
        assert np.percentile(dist, 95) < 2e-3, name
        seen += 1
    assert seen >= 4


def test_segmentation_sees_each_visible_object_where_it_projects(env):
    cam = env.camera("front", 320, 240)
    seg = env.render("front", 320, 240, modalities=("seg",))["seg"]
    for name in env.objects:
        top = env.object_position(name) + [0, 0, env.object_mesh(name).extents[2] / 2 - 1e-3]
        (u, v), = np.rint(project(top[None], cam.K, cam.T_world_cam)).astype(int)
        assert env.geom_to_object[int(seg[v, u])] in (name, "robot"), name


def test_raycast_fallback_matches_gl(env):
    gl = env.render("front", 160, 120)
    ray = render_raycast(env.model, env.data, env.camera("front", 160, 120))
    same = (gl["seg"] == ray["seg"])
    assert same.mean() > 0.98
    both = same & (gl["seg"] >= 0)
    assert np.median(np.abs(gl["depth"][both] - ray["depth"][both])) < 5e-4
    assert ray["rgb"].shape == (120, 160, 3) and ray["rgb"].max() > 0


def test_no_gl_backend_names_the_fix_and_auto_falls_back(monkeypatch):
    def broken(*args, **kwargs):
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(render_mod.mujoco, "Renderer", broken)
    env = make_env("touch_cube", seed=0)
    gl_only = SceneRenderer(env.model, backend="gl")
    with pytest.raises(RenderBackendError, match="set MUJOCO_GL=egl .* libosmesa6 .* MUJOCO_GL=osmesa"):
        gl_only.render(env.data, "front", 32, 24)
    out = SceneRenderer(env.model, backend="auto").render(env.data, "front", 32, 24)
    assert out["depth"].shape == (24, 32) and (out["seg"] >= 0).any()


def test_wrist_camera_moves_with_the_hand():
    env = make_env("touch_cube", seed=0)
    before = env.camera("wrist").T_world_cam
    env.step(np.r_[env.arm_qpos() + np.array([0.3, 0, 0, 0, 0, 0, 0]), 1.0])
    env.step(env.last_action)
    after = env.camera("wrist").T_world_cam
    assert np.linalg.norm(after[:3, 3] - before[:3, 3]) > 0.05
    # it looks roughly down the gripper (hand z axis)
    assert after[:3, 2] @ env.ee_rotation()[:, 2] > 0.9


def test_env_can_render_without_gl():
    env = make_env("touch_cube", seed=0, render_backend="raycast")
    out = env.render("front", 40, 30)
    assert set(out) == {"rgb", "depth", "seg"}
    cubes = {g for g, o in env.geom_to_object.items() if o.endswith("cube")}
    assert np.isin(out["seg"], list(cubes)).any()
    assert (out["depth"][out["seg"] < 0] == 0).all() and (out["depth"][out["seg"] >= 0] > 0).all()

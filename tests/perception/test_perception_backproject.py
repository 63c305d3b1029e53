import numpy as np
import pytest
from conftest import box_distance, default_boxes, look_at, raycast

from perception.backproject import (
    backproject,
    backproject_pixels,
    fuse,
    point_map,
    project,
    valid_depth,
)
from perception.errors import PerceptionError


def test_backproject_lands_exactly_on_known_geometry():
    cam = look_at((0.75, 0.1, 0.55), (0.0, 0.0, 0.0))
    boxes = default_boxes()
    frame, _ = raycast(cam, boxes)
    for i, box in enumerate(boxes):
        pts = backproject(frame["depth"], cam.K, cam.T_world_cam, mask=frame["seg"] == i + 1)
        assert len(pts) > 20
        # float32 depth at ~1 m: ~1e-7 relative error
        assert box_distance(pts, box).max() < 2e-6
    table = backproject(frame["depth"], cam.K, cam.T_world_cam, mask=frame["seg"] == 0)
    assert np.abs(table[:, 2]).max() < 2e-6


def test_project_inverts_backproject():
    cam = look_at((0.6, -0.3, 0.5), (0.0, 0.05, 0.0), width=64, height=48)
    frame, _ = raycast(cam, default_boxes())
    pts, pix = backproject(frame["depth"], cam.K, cam.T_world_cam, return_pixels=True)
    uv, z = project(pts, cam.K, cam.T_world_cam, return_depth=True)
    np.testing.assert_allclose(uv, pix, atol=1e-6)
    v, u = pix[:, 1], pix[:, 0]
    np.testing.assert_allclose(z, frame["depth"][v, u], rtol=1e-6)
    np.testing.assert_allclose(backproject_pixels(frame["depth"], cam.K, cam.T_world_cam, pix), pts)


def test_project_behind_camera_is_nan():
    cam = look_at((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    uv = project(np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), cam.K, cam.T_world_cam)
    assert np.isnan(uv[0]).all() and np.isfinite(uv[1]).all()
    np.testing.assert_allclose(uv[1], cam.K[:2, 2])


def test_invalid_depth_rule():
    depth = np.array([[1.0, np.nan, np.inf], [-np.inf, 0.0, -1.0], [2.0, 5.0, 1e-3]], np.float32)
    np.testing.assert_array_equal(
        valid_depth(depth, max_depth=3.0),
        [[True, False, False], [False, False, False], [True, False, True]],
    )
    cam = look_at((1.0, 0.0, 1.0), (0.0, 0.0, 0.0), width=3, height=3)
    pts, pix = backproject(depth, cam.K, cam.T_world_cam, max_depth=3.0, return_pixels=True)
    assert pts.shape == (3, 3) and np.isfinite(pts).all()
    np.testing.assert_array_equal(pix, [[0, 0], [0, 2], [2, 2]])
    empty = backproject(np.full((4, 4), np.nan), cam.K, cam.T_world_cam)
    assert empty.shape == (0, 3)
    with pytest.raises(PerceptionError, match="invalid depth"):
        backproject_pixels(depth, cam.K, cam.T_world_cam, np.array([[1, 0]]))


def test_point_map_marks_invalid_pixels_nan():
    cam = look_at((1.0, 0.0, 1.0), (0.0, 0.0, 0.0), width=4, height=3)
    depth = np.ones((3, 4), np.float32)
    depth[1, 2] = np.nan
    pm = point_map(depth, cam.K, cam.T_world_cam)
    assert pm.shape == (3, 4, 3)
    assert np.isnan(pm[1, 2]).all() and np.isfinite(np.delete(pm.reshape(-1, 3), 6, axis=0)).all()


def test_bad_shapes_raise_clear_errors():
    cam = look_at((1.0, 0.0, 1.0), (0.0, 0.0, 0.0), width=4, height=3)
    with pytest.raises(PerceptionError, match="2-D"):
        backproject(np.ones(5), cam.K, cam.T_world_cam)
    with pytest.raises(PerceptionError, match="mask shape"):
        backproject(np.ones((3, 4)), cam.K, cam.T_world_cam, mask=np.ones((4, 3), bool))
    with pytest.raises(PerceptionError, match=r"\(3, 3\)"):
        backproject(np.ones((3, 4)), np.eye(4), cam.T_world_cam)


def test_fuse_concatenates_and_voxel_dedups():
    a = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    b = np.array([[0.0001, 0.0, 0.0], [0.5, 0.5, 0.5]])
    assert fuse([a, b]).shape == (4, 3)
    dedup = fuse([a, b], voxel=0.01)
    assert dedup.shape == (3, 3)
    np.testing.assert_array_equal(dedup[0], a[0])

"""Episode videos: projection matches the simulator's camera, overlays land where they should."""

from __future__ import annotations

import numpy as np

from perception.backproject import project as project_points
from vls.video import EpisodeVideo, draw_overlay


def test_projection_matches_the_scene_camera():
    from sim import make_env

    env = make_env("touch_cube", "none", 0)
    cam = env.camera("front", 320, 240)
    pts = np.array([env.object_position(n) for n in env.objects])
    uv = project_points(pts, cam.K, cam.T_world_cam)
    assert ((uv >= 0) & (uv < [320, 240])).all()  # every object is in view
    behind = cam.T_world_cam[:3, 3] - 0.5 * cam.T_world_cam[:3, 2]  # half a metre behind the lens
    assert np.isnan(project_points(behind[None], cam.K, cam.T_world_cam)).all()
    env.close()


def test_overlay_draws_at_the_projected_pixels_and_video_round_trips(tmp_path):
    import imageio.v2 as imageio

    K = np.array([[100.0, 0, 31.5], [0, 100.0, 23.5], [0, 0, 1]])
    T = np.eye(4)
    img = np.zeros((48, 64, 3), np.uint8)
    traj = np.array([[x, 0.0, 1.0] for x in np.linspace(-0.1, 0.1, 8)])
    out = draw_overlay(img, K, T, trajectory=traj, scale=2)
    assert out.shape == (96, 128, 3) and img.max() == 0  # the input is left alone
    u, v = project_points(traj[4:5], K, T)[0]
    assert out[int(round((v + 0.5) * 2 - 0.5)), int(round((u + 0.5) * 2 - 0.5))].any()
    assert not out[90:, :10].any()  # far from the drawing: untouched
    video = EpisodeVideo(fps=10)
    for i in range(5):
        video.add(draw_overlay(img, K, T, keypoints=traj[i:i + 1], lines=[f"step {i}"], scale=1))
    path = video.save(tmp_path / "v.mp4")
    frames = [f for f in imageio.get_reader(path)]  # list() trips over len() == inf
    assert len(frames) == 5 and frames[0].shape == (48, 64, 3)
    assert EpisodeVideo().save(tmp_path / "empty.mp4") is None


def test_overlay_text_halo_hugs_the_letters():
    # OpenCV spaces a thicker stroke wider: an outline drawn that way drifts off the letters
    # towards the end of a line (the digits of "lambda 10000.0" looked doubled)
    import cv2

    line = "vls | stage 1/1 | lambda 10000.0"
    img = draw_overlay(np.full((40, 320, 3), 128, np.uint8), np.eye(3), np.eye(4), lines=[line])
    white = (img > 230).all(-1)
    dark = (img < 60).all(-1)
    near_white = cv2.dilate(white.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=2).astype(bool)
    assert white.sum() > 200 and dark.sum() > 200
    assert (dark & ~near_white).sum() == 0

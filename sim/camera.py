"""Pinhole camera parameters of MuJoCo cameras in the OpenCV convention.

OpenCV camera frame: x right, y down, z forward (MuJoCo cameras look along their -z with y up,
so ``R_world_cv = R_world_mj @ diag(1, -1, -1)``). Pixel (u, v) = (column, row) indexes pixel
centres: a pixel's centre is at integer coordinates, hence ``cx = (W - 1) / 2``,
``cy = (H - 1) / 2`` and ``fx = fy = (H / 2) / tan(fovy / 2)`` for MuJoCo's square pixels.
Depth is z-depth (distance along the optical axis) in metres. Projection and back-projection
of points live in one place, ``perception.backproject``; this module only describes cameras
(and the rays the GL-free renderer casts).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

_MJ_TO_CV = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraParams:
    """Intrinsics K (3, 3), extrinsics T_world_cam (4, 4) (camera -> world), image size."""

    K: np.ndarray
    T_world_cam: np.ndarray
    width: int
    height: int

    def __post_init__(self):
        if self.K.shape != (3, 3) or self.T_world_cam.shape != (4, 4):
            raise ValueError(f"K must be (3, 3) and T_world_cam (4, 4); got {self.K.shape}, "
                             f"{self.T_world_cam.shape}")
        if self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")

    @property
    def position(self) -> np.ndarray:
        """Camera centre in the world (3,)."""
        return self.T_world_cam[:3, 3].copy()

    def rays_cam(self, uv: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) -> ray directions in the camera frame (N, 3) with z = 1."""
        fx, fy = self.K[0, 0], self.K[1, 1]
        cx, cy = self.K[0, 2], self.K[1, 2]
        return np.stack([(uv[:, 0] - cx) / fx, (uv[:, 1] - cy) / fy, np.ones(len(uv))], axis=1)

    def pixel_grid(self) -> np.ndarray:
        """All pixel centres (H * W, 2) [u, v], row-major (v slowest)."""
        v, u = np.mgrid[0:self.height, 0:self.width]
        return np.stack([u.ravel(), v.ravel()], axis=1).astype(float)


def camera_params(model: mujoco.MjModel, data: mujoco.MjData, camera: str | int,
                  width: int, height: int) -> CameraParams:
    """CameraParams of a MuJoCo camera (by name or id) at its current pose (``data`` after
    ``mj_forward``/``mj_step``)."""
    cam_id = camera if isinstance(camera, int) else mujoco.mj_name2id(
        model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam_id < 0 or cam_id >= model.ncam:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        raise ValueError(f"unknown camera {camera!r}; choose from {names}")
    fovy = np.deg2rad(model.cam_fovy[cam_id])
    f = 0.5 * height / np.tan(0.5 * fovy)
    K = np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = data.cam_xmat[cam_id].reshape(3, 3) @ _MJ_TO_CV
    T[:3, 3] = data.cam_xpos[cam_id]
    return CameraParams(K=K, T_world_cam=T, width=int(width), height=int(height))

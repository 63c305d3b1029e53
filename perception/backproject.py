"""Pinhole back-projection and projection between depth images and world-frame points.

Conventions (OpenCV, as ``env.camera`` returns them):

- ``K`` (3, 3) intrinsics; pixel ``(u, v)`` is column ``u``, row ``v``, and its centre sits at the
  integer coordinates ``(u, v)``.
- ``T_world_cam`` (4, 4) maps camera-frame points to the world frame; the camera looks along
  its +z axis, x right, y down.
- ``depth`` (H, W) is z-depth in metres (distance along the optical axis, what MuJoCo's depth
  render gives), not the length of the ray.

Invalid depth rule: a pixel is valid iff its depth is finite and ``0 < depth <= max_depth``.
NaN, +/-inf, zero, negative and too-far pixels (the empty background that a renderer fills with
its far plane) are skipped silently; they never raise. An image with no valid pixel yields an
empty ``(0, 3)`` array; callers that need points raise :class:`EmptyDepthError` themselves.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from perception.errors import PerceptionError


def _check_camera(K: np.ndarray, T_world_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    K = np.asarray(K, dtype=np.float64)
    T = np.asarray(T_world_cam, dtype=np.float64)
    if K.shape != (3, 3):
        raise PerceptionError(f"K must be a (3, 3) intrinsics matrix, got shape {K.shape}")
    if T.shape != (4, 4):
        raise PerceptionError(f"T_world_cam must be a (4, 4) pose, got shape {T.shape}")
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(T))):
        raise PerceptionError("camera matrices contain NaN or inf; check the camera pose")
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise PerceptionError(f"focal lengths must be positive, got fx={K[0, 0]}, fy={K[1, 1]}")
    return K, T


def valid_depth(depth: np.ndarray, max_depth: float = np.inf) -> np.ndarray:
    """Boolean (H, W) mask of the pixels the invalid-depth rule keeps."""
    depth = np.asarray(depth)
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth > 0) & (depth <= max_depth)


def backproject(
    depth: np.ndarray,
    K: np.ndarray,
    T_world_cam: np.ndarray,
    mask: np.ndarray | None = None,
    *,
    max_depth: float = np.inf,
    return_pixels: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Depth pixels -> world-frame points.

    depth: (H, W) z-depth, metres. K: (3, 3). T_world_cam: (4, 4) camera-to-world.
    mask: optional (H, W) bool; only pixels where it is True (and the depth is valid) are used.
    Returns points (N, 3) float64 in row-major pixel order, and with ``return_pixels`` also the
    (N, 2) int ``(u, v)`` pixel of each point.
    """
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise PerceptionError(f"depth must be a 2-D (H, W) image, got shape {depth.shape}")
    K, T = _check_camera(K, T_world_cam)
    keep = valid_depth(depth, max_depth)
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != depth.shape:
            raise PerceptionError(f"mask shape {mask.shape} differs from depth shape {depth.shape}")
        keep &= mask
    v, u = np.nonzero(keep)
    points = _lift(u, v, depth[v, u], K, T)
    if return_pixels:
        return points, np.stack([u, v], axis=1).astype(np.int64)
    return points


def _lift(u: np.ndarray, v: np.ndarray, z: np.ndarray, K: np.ndarray, T: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=np.float64)
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=1) @ T[:3, :3].T + T[:3, 3]


def backproject_pixels(
    depth: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray, pixels: np.ndarray,
) -> np.ndarray:
    """World points (N, 3) of the given (N, 2) int ``(u, v)`` pixels, in that order.

    The caller picks the pixels (e.g. from a mask that already excludes invalid depth);
    an invalid depth at a requested pixel raises, since it has no point.
    """
    depth = np.asarray(depth)
    K, T = _check_camera(K, T_world_cam)
    pixels = np.asarray(pixels, dtype=np.int64).reshape(-1, 2)
    u, v = pixels[:, 0], pixels[:, 1]
    h, w = depth.shape
    if len(pixels) and (u.min() < 0 or v.min() < 0 or u.max() >= w or v.max() >= h):
        raise PerceptionError(f"pixels outside the {w}x{h} depth image")
    z = depth[v, u]
    if not np.all(valid_depth(z)):
        raise PerceptionError(
            f"{int((~valid_depth(z)).sum())} requested pixels have invalid depth (NaN, inf or <= 0); "
            "mask them out first (perception.backproject.valid_depth)"
        )
    return _lift(u, v, z, K, T)


def project(
    points: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray, *, return_depth: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """World-frame points -> continuous pixel coordinates.

    points: (N, 3) metres. Returns (N, 2) float64 ``(u, v)``; points at or behind the camera
    plane (z <= 0) get NaN. With ``return_depth`` also returns their (N,) z-depth.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    K, T = _check_camera(K, T_world_cam)
    R, t = T[:3, :3], T[:3, 3]
    cam = (points - t) @ R  # R^T (p - t), row-wise
    z = cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * cam[:, 0] / z + K[0, 2]
        v = K[1, 1] * cam[:, 1] / z + K[1, 2]
    uv = np.stack([u, v], axis=1)
    uv[z <= 0] = np.nan
    if return_depth:
        return uv, z
    return uv


def camera_center(T_world_cam: np.ndarray) -> np.ndarray:
    """(3,) world position of the camera's optical centre."""
    return np.asarray(T_world_cam, dtype=np.float64)[:3, 3].copy()


def fuse(clouds: Sequence[np.ndarray], voxel: float | None = None) -> np.ndarray:
    """Concatenate world-frame point clouds from several cameras, e.g. front and wrist.

    clouds: sequence of (N_i, 3). voxel: if given, keep one point (the first) per cube of that
    edge length so overlapping views do not double the density. Returns (N, 3).
    """
    parts = [np.asarray(c, dtype=np.float64).reshape(-1, 3) for c in clouds]
    points = np.concatenate(parts, axis=0) if parts else np.zeros((0, 3))
    if voxel is not None and len(points):
        if voxel <= 0:
            raise PerceptionError(f"voxel must be positive, got {voxel}")
        keys = np.floor(points / voxel).astype(np.int64)
        _, first = np.unique(keys, axis=0, return_index=True)
        points = points[np.sort(first)]
    return points


def point_map(
    depth: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray, *, max_depth: float = np.inf,
) -> np.ndarray:
    """Dense (H, W, 3) world-frame point per pixel; NaN where the depth is invalid."""
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise PerceptionError(f"depth must be a 2-D (H, W) image, got shape {depth.shape}")
    K, T = _check_camera(K, T_world_cam)
    h, w = depth.shape
    z = np.where(valid_depth(depth, max_depth), depth, np.nan).astype(np.float64)
    x = ((np.arange(w) - K[0, 2]) / K[0, 0])[None, :] * z
    y = ((np.arange(h) - K[1, 2]) / K[1, 1])[:, None] * z
    return np.stack([x, y, z], axis=-1) @ T[:3, :3].T + T[:3, 3]

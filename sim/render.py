"""Headless rendering of RGB, metric depth and geom segmentation.

Two backends:

- ``"gl"``: ``mujoco.Renderer`` (OpenGL through MUJOCO_GL=egl/osmesa/glfw), one renderer per
  image size, reused across frames. For perception renders shadows and reflections are off
  (they dominate render time and only confuse segmentation).
- ``"raycast"``: no OpenGL at all; one ``mujoco.mj_multiRay`` call from the camera centre
  through every pixel centre gives z-depth and geom ids, and a flat Lambert shading of the geom
  colors stands in for RGB.

``"auto"`` uses GL and falls back to ray casting (with one warning) when no GL backend works.
Outputs: ``rgb (H, W, 3) uint8``, ``depth (H, W) float32`` z-depth in metres (0 where nothing
was hit), ``seg (H, W) int32`` geom id or -1.
"""

from __future__ import annotations

import logging
import os

import mujoco
import numpy as np

from sim.camera import CameraParams, camera_params

logger = logging.getLogger(__name__)

MODALITIES = ("rgb", "depth", "seg")
BACKENDS = ("auto", "gl", "raycast")
_OBJ_GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)   # a plain int: comparing arrays to the enum is slow
VISIBLE_GROUPS = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)   # geom groups 0-2 are drawn


class RenderBackendError(RuntimeError):
    """No OpenGL backend could be created."""


def gl_error_message(err: BaseException) -> str:
    chosen = os.environ.get("MUJOCO_GL", "<unset>")
    return (
        f"no OpenGL backend for MuJoCo rendering (MUJOCO_GL={chosen}: {err}); "
        "set MUJOCO_GL=egl (Mesa) or install libosmesa6 and set MUJOCO_GL=osmesa, "
        "or render with backend='raycast' (depth + segmentation without GL)"
    )


class SceneRenderer:
    """Renders one model's cameras. Keeps one ``mujoco.Renderer`` per (width, height).

    shadows/reflections: False for perception renders (default); True for videos.
    """

    def __init__(self, model: mujoco.MjModel, backend: str = "auto",
                 shadows: bool = False, reflections: bool = False):
        if backend not in BACKENDS:
            raise ValueError(f"unknown render backend {backend!r}; choose from {list(BACKENDS)}")
        self.model = model
        self.backend = backend
        self.shadows = shadows
        self.reflections = reflections
        self._gl: dict[tuple[int, int], mujoco.Renderer] = {}
        self._gl_failed: str | None = None
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = VISIBLE_GROUPS
        self._option.sitegroup[:] = 0

    def close(self) -> None:
        for r in self._gl.values():
            r.close()
        self._gl.clear()

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._gl:
            if self._gl_failed is not None:
                raise RenderBackendError(self._gl_failed)
            try:
                r = mujoco.Renderer(self.model, height=height, width=width)
            except Exception as err:  # noqa: BLE001 - mujoco raises several types here
                self._gl_failed = gl_error_message(err)
                raise RenderBackendError(self._gl_failed) from err
            self._gl[key] = r
        return self._gl[key]

    def render(self, data: mujoco.MjData, camera: str, width: int = 320, height: int = 240,
               modalities: tuple[str, ...] = MODALITIES) -> dict[str, np.ndarray]:
        """Render the requested modalities from ``camera``; see the module docstring."""
        bad = [m for m in modalities if m not in MODALITIES]
        if bad:
            raise ValueError(f"unknown modalities {bad}; choose from {list(MODALITIES)}")
        max_w, max_h = self.model.vis.global_.offwidth, self.model.vis.global_.offheight
        if width > max_w or height > max_h:
            raise ValueError(f"{width}x{height} exceeds the model's offscreen buffer {max_w}x{max_h}")
        if self.backend == "raycast":
            return render_raycast(self.model, data, camera_params(self.model, data, camera, width, height),
                                  modalities)
        try:
            return self._render_gl(data, camera, width, height, modalities)
        except RenderBackendError:
            if self.backend == "gl":
                raise
            if self._gl_failed and not getattr(self, "_warned", False):
                logger.warning("%s; falling back to ray casting", self._gl_failed)
                self._warned = True
            return render_raycast(self.model, data, camera_params(self.model, data, camera, width, height),
                                  modalities)

    def _render_gl(self, data, camera, width, height, modalities) -> dict[str, np.ndarray]:
        r = self._renderer(width, height)
        r.update_scene(data, camera=camera, scene_option=self._option)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self.shadows)
        r.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = int(self.reflections)
        return read_modalities(r, self.model, modalities)


def render_raycast(model: mujoco.MjModel, data: mujoco.MjData, cam: CameraParams,
                   modalities: tuple[str, ...] = MODALITIES) -> dict[str, np.ndarray]:
    """GL-free render: ``mj_multiRay`` through every pixel centre of ``cam``.

    Returns the same dict as the GL path; rgb is geom color x (0.35 + 0.65 |cos|) shading.
    """
    uv = cam.pixel_grid()
    rays_cam = cam.rays_cam(uv)                             # (N, 3), z = 1
    R = cam.T_world_cam[:3, :3]
    rays = rays_cam @ R.T                                   # world directions, camera-z = 1
    n = len(rays)
    geomid = np.full(n, -1, dtype=np.int32)
    dist = np.full(n, -1.0)
    normal = np.zeros(3 * n) if "rgb" in modalities else None
    mujoco.mj_multiRay(model, data, cam.position, rays.ravel(), VISIBLE_GROUPS, 1, -1,
                       geomid, dist, normal, n, 1e3)
    hit = geomid >= 0
    shape = (cam.height, cam.width)
    out: dict[str, np.ndarray] = {}
    if "depth" in modalities:
        # dist is in units of the (unnormalised) ray, whose camera-z component is 1: z-depth
        out["depth"] = np.where(hit, dist, 0.0).astype(np.float32).reshape(shape)
    if "seg" in modalities:
        out["seg"] = np.where(hit, geomid, -1).astype(np.int32).reshape(shape)
    if "rgb" in modalities:
        unit = rays / np.linalg.norm(rays, axis=1, keepdims=True)
        cos = np.abs(np.sum(normal.reshape(n, 3) * unit, axis=1))
        color = np.zeros((n, 3))
        color[hit] = model.geom_rgba[geomid[hit], :3]
        mat = model.geom_matid[geomid[hit]]
        has_mat = mat >= 0
        idx = np.flatnonzero(hit)[has_mat]
        color[idx] = model.mat_rgba[mat[has_mat], :3]
        shade = np.where(hit, 0.35 + 0.65 * cos, 0.0)
        out["rgb"] = np.clip(color * shade[:, None] * 255.0, 0, 255).astype(np.uint8).reshape(*shape, 3)
    return out


def read_modalities(r: mujoco.Renderer, model: mujoco.MjModel,
                    modalities: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Render the scene already set up in ``r``: {"rgb": (H,W,3) uint8, "seg": (H,W) int32 geom
    id or -1, "depth": (H,W) float32 z-depth m, 0 where nothing was hit}, the ones asked for."""
    out: dict[str, np.ndarray] = {}
    if "rgb" in modalities:
        out["rgb"] = r.render().copy()
    if "seg" in modalities:
        r.enable_segmentation_rendering()
        raw = r.render()
        r.disable_segmentation_rendering()
        out["seg"] = np.where(raw[..., 1] == _OBJ_GEOM, raw[..., 0], -1).astype(np.int32)
    if "depth" in modalities:
        r.enable_depth_rendering()
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        far = model.vis.map.zfar * model.stat.extent
        depth[depth >= 0.999 * far] = 0.0          # nothing hit: the far plane
        out["depth"] = depth
    return out

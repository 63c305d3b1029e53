"""Synthetic RGB-D scenes with exactly known geometry: a table plane z = 0 and axis-aligned
boxes, ray-cast analytically from a pinhole camera (OpenCV convention)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pytest

# Headless rendering for the simulator tests; must be set before mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")


@dataclass
class Cam:
    K: np.ndarray
    T_world_cam: np.ndarray
    width: int
    height: int


def look_at(pos, target, width=160, height=120, fovy_deg=50.0) -> Cam:
    """OpenCV camera at ``pos`` looking at ``target`` (x right, y down, z forward)."""
    pos, target = np.asarray(pos, float), np.asarray(target, float)
    z = target - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], axis=1)
    T[:3, 3] = pos
    f = 0.5 * height / np.tan(np.radians(fovy_deg) / 2)
    K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
    return Cam(K, T, width, height)


@dataclass
class Box:
    name: str
    center: tuple[float, float, float]
    half: tuple[float, float, float]
    rgb: tuple[int, int, int]


def raycast(cam: Cam, boxes: list[Box], table_rgb=(200, 180, 150), table_half=(0.6, 0.6)):
    """Render {"rgb", "depth", "seg"} and return it with geom_to_object (table id 0, box i -> i+1).

    Rays that miss everything get depth +inf (background). Top faces are lit fully, sides at 70%.
    """
    h, w = cam.height, cam.width
    v, u = np.mgrid[0:h, 0:w].astype(float)
    d_cam = np.stack([(u - cam.K[0, 2]) / cam.K[0, 0], (v - cam.K[1, 2]) / cam.K[1, 1], np.ones_like(u)], -1)
    R, o = cam.T_world_cam[:3, :3], cam.T_world_cam[:3, 3]
    d = d_cam @ R.T  # world direction whose camera-z component is 1: t == z-depth
    depth = np.full((h, w), np.inf)
    seg = np.full((h, w), -1, np.int32)
    rgb = np.zeros((h, w, 3), np.uint8)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[2] / d[..., 2]
        hit = (t > 0) & (np.abs(o[0] + t * d[..., 0]) <= table_half[0]) & (np.abs(o[1] + t * d[..., 1]) <= table_half[1])
        depth[hit], seg[hit], rgb[hit] = t[hit], 0, table_rgb
        for i, b in enumerate(boxes):
            c, hb = np.asarray(b.center), np.asarray(b.half)
            t0 = (c - hb - o) / d
            t1 = (c + hb - o) / d
            tmin = np.minimum(t0, t1)
            tnear = tmin.max(-1)
            tfar = np.maximum(t0, t1).min(-1)
            ok = (tnear <= tfar) & (tnear > 0) & (tnear < depth)
            top = ok & (tmin.argmax(-1) == 2)
            depth[ok], seg[ok] = tnear[ok], i + 1
            rgb[ok] = (np.asarray(b.rgb) * 0.7).astype(np.uint8)
            rgb[top] = b.rgb
    g2o = {0: "table", **{i + 1: b.name for i, b in enumerate(boxes)}}
    return {"rgb": rgb, "depth": depth.astype(np.float32), "seg": seg}, g2o


CUBE = 0.02  # half edge


def default_boxes() -> list[Box]:
    return [
        Box("red cube", (0.05, -0.12, CUBE), (CUBE, CUBE, CUBE), (220, 30, 25)),
        Box("blue cube", (0.10, 0.10, CUBE), (CUBE, CUBE, CUBE), (30, 60, 220)),
        Box("green plate", (-0.12, 0.02, 0.005), (0.06, 0.06, 0.005), (40, 180, 50)),
    ]


@pytest.fixture
def scene():
    """(frames, cameras, geom_to_object, boxes) of a front view of three objects."""
    cam = look_at((0.75, 0.0, 0.55), (0.0, 0.0, 0.0))
    boxes = default_boxes()
    frame, g2o = raycast(cam, boxes)
    return {"front": frame}, {"front": cam}, g2o, boxes


def box_distance(points: np.ndarray, box: Box) -> np.ndarray:
    """Distance (N,) of points to the surface of an axis-aligned box."""
    q = np.abs(points - np.asarray(box.center)) - np.asarray(box.half)
    outside = np.linalg.norm(np.maximum(q, 0), axis=1)
    inside = np.minimum(q.max(axis=1), 0)
    return np.abs(outside + inside)

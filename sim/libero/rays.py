"""Vertical rays into a LIBERO scene that look past the robot: what stands under a point.

The scripted experts ask "what is under this finger?" before they commit to a grasp. A ray cast
from above that point meets the robot's own hand first whenever the hand already hovers there
(traced: the libero_spatial expert, re-choosing a bowl's rim point over the bowl, read its own
fingers as a drawer wall and moved the grasp away; experiments/028-libero, session 6), so the
experts pass the robot's bodies (``robot_bodies``) in the skip set of every ray.
"""

from __future__ import annotations

import mujoco
import numpy as np

ROBOT_PREFIXES = ("robot0", "gripper0", "mount0")
COLLISION_GROUPS = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # robosuite's collision geoms
_DOWN = np.array([0.0, 0.0, -1.0])


def robot_bodies(model: mujoco.MjModel) -> set[int]:
    """Body ids of the arm, its gripper and its mount (robosuite's name prefixes)."""
    return {b for b in range(model.nbody)
            if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith(ROBOT_PREFIXES)}


def _in_tree(model: mujoco.MjModel, body: int, roots: set[int]) -> bool:
    while body > 0:
        if body in roots:
            return True
        body = int(model.body_parentid[body])
    return False


def height_under(model: mujoco.MjModel, data: mujoco.MjData, xy, top: float,
                 skip: set[int]) -> float | None:
    """Height [m] of the highest collision geom under ``xy`` (2,) below ``top``, or None if the
    ray meets nothing. Geoms of the bodies in ``skip`` and of their sub-trees are looked through;
    only what ``skip`` names is, so a caller that must not see the robot includes
    ``robot_bodies(model)``."""
    geom = np.zeros(1, dtype=np.int32)
    start = np.array([xy[0], xy[1], top], dtype=float)
    for _ in range(8):
        dist = mujoco.mj_ray(model, data, start, _DOWN, COLLISION_GROUPS, 1, -1, geom)
        if dist < 0:
            return None
        z = float(start[2] - dist)
        if not _in_tree(model, int(model.geom_bodyid[geom[0]]), skip):
            return z
        start = np.array([xy[0], xy[1], z - 1e-4])
    return None

"""The perceivable parts of LIBERO's articulated fixtures: drawer handles and stove knobs.

A fixture such as the wooden cabinet or the flat stove is one LIBERO object, but the goals act
on its parts ("open the middle drawer", "turn on the stove"): a reward program needs keypoints
on the handle or the knob, not on the whole cabinet. ``fixture_parts`` finds the parts from the
model's structure alone (joints and visual geoms), as the scripted expert finds what it grasps:

- a **slide joint** of a fixture whose LIBERO articulation declares ``default_open_ranges`` is a
  drawer; its handle is the drawer body's visual geom whose centre lies farthest along the
  opening direction (the joint axis times the sign of the open range): the bar in front of the
  drawer's face. Named ``"<fixture> <level> drawer handle"`` with the level word of the joint's
  name (``wooden_cabinet_1_top_level`` -> "wooden cabinet top drawer handle"), else
  ``"<fixture> drawer handle"``. This assumes the handle is its own mesh (LIBERO's cabinets);
  a drawer drawn as one mesh would hand over the whole drawer as its "handle".
- a **hinge joint** of a fixture that declares ``default_turnon_ranges`` is a knob; the knob is
  every visual geom of the joint's body and its children. Named ``"<fixture> knob"``.

Other articulations (hinged doors, faucets) get no part. Same-named parts are numbered
(" 1", " 2" by joint order). Only names and geoms leave this module: no joint axis, range or
opening direction is exposed to perception (the world seam gives names and masks).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import mujoco
import numpy as np

VISUAL_GROUP = 1                        # robosuite: group 1 visual geoms, group 0 collision
LEVEL_WORDS = ("top", "middle", "bottom")


@dataclass(frozen=True)
class Part:
    """A perceivable part of fixture ``owner``: readable ``name``, the MuJoCo ``body`` (name and
    id) that carries it, and its visual ``geoms`` (ids)."""

    name: str
    owner: str
    body: str
    body_id: int
    geoms: tuple[int, ...]


def _subtree(model: mujoco.MjModel, root: int) -> set[int]:
    """Body ids of ``root`` and every body below it."""
    out = {root}
    for b in range(root + 1, model.nbody):
        if int(model.body_parentid[b]) in out:
            out.add(b)
    return out


def _visual_geoms(model: mujoco.MjModel, bodies: set[int]) -> list[int]:
    return [g for g in range(model.ngeom)
            if int(model.geom_bodyid[g]) in bodies and int(model.geom_group[g]) == VISUAL_GROUP]


def _level(joint_name: str) -> str | None:
    words = re.findall(r"[a-z]+", joint_name.lower())
    return next((w for w in words if w in LEVEL_WORDS), None)


def fixture_parts(model: mujoco.MjModel, data: mujoco.MjData, root_body: int, owner: str,
                  articulation: dict) -> list[Part]:
    """The drawer handles and knobs of the fixture whose root body is ``root_body``, named after
    ``owner`` (its readable name); ``articulation``: the LIBERO object's
    ``object_properties["articulation"]`` (``{}`` for a fixture without one). ``data`` must be
    forwarded (world joint axes and geom positions are read)."""
    opens = list(articulation.get("default_open_ranges") or [])
    turns_on = bool(articulation.get("default_turnon_ranges"))
    bodies = _subtree(model, root_body)
    found: list[tuple[str, int, list[int]]] = []
    for j in range(model.njnt):
        body = int(model.jnt_bodyid[j])
        if body not in bodies:
            continue
        kind = int(model.jnt_type[j])
        if kind == mujoco.mjtJoint.mjJNT_SLIDE and opens:
            direction = data.xaxis[j] * float(np.sign(np.mean(opens)))
            geoms = _visual_geoms(model, {body})
            if not geoms:
                continue
            handle = max(geoms, key=lambda g: float(data.geom_xpos[g] @ direction))
            level = _level(model.joint(j).name)
            found.append((f"{owner} {level} drawer handle" if level else f"{owner} drawer handle",
                          body, [handle]))
        elif kind == mujoco.mjtJoint.mjJNT_HINGE and turns_on:
            geoms = _visual_geoms(model, _subtree(model, body))
            if geoms:
                found.append((f"{owner} knob", body, geoms))
    names = [n for n, _, _ in found]
    parts, seen = [], {}
    for name, body, geoms in found:
        if names.count(name) > 1:
            seen[name] = seen.get(name, 0) + 1
            name = f"{name} {seen[name]}"
        parts.append(Part(name, owner, mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, body), body,
                          tuple(geoms)))
    return parts

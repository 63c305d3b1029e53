"""Parts of LIBERO's articulated fixtures behind the world seam (libero_goal/0, init state 0):
names, geoms, masks against the render, keypoints from the oracle segmenter, and a handle that
follows its opened drawer. One world per module (~7 s to build on 2 cores)."""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from sim.libero import require_libero

HANDLES = {f"wooden cabinet {lvl} drawer handle": f"wooden_cabinet_1_{lvl}_level"
           for lvl in ("top", "middle", "bottom")}


@pytest.fixture(scope="module")
def world():
    require_libero()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from sim.libero import factory

    w = factory("libero_goal/0", "none", 0, init_state=0)
    yield w
    w.close()


def _geom_box(world, g: int) -> tuple[np.ndarray, np.ndarray]:
    """World-frame (lo (3,), hi (3,)) of mesh geom ``g``'s vertices now."""
    m, d = world.model, world.data
    mid = m.geom_dataid[g]
    v = m.mesh_vert[m.mesh_vertadr[mid]: m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
    p = v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
    return p.min(0), p.max(0)


def _part_geoms(world, name: str) -> list[int]:
    return [g for g, n in world.geom_to_object.items() if n == name]


def test_parts_are_named_objects_without_observation_slots(world):
    from sim.libero.world import MAX_OBJECTS

    assert world.parts == {**dict.fromkeys(HANDLES, "wooden cabinet"), "stove knob": "stove"}
    names = list(world.objects)
    whole = names[:len(names) - len(world.parts)]
    assert set(names[len(whole):]) == set(world.parts)         # parts come after the objects
    assert world.fixtures == ("stove", "wine rack", "wooden cabinet")
    assert set(world.libero_names) == set(whole)
    obs = world.observation()
    assert obs["objects"].shape == (MAX_OBJECTS, 4) and int(obs["object_mask"].sum()) == len(whole)
    for k, name in enumerate(whole):                          # slots: the whole objects, in order
        np.testing.assert_allclose(obs["objects"][k, :3], world.object_position(name), atol=1e-5)


def test_part_geoms_are_the_handle_bars_and_the_knob(world):
    m, d = world.model, world.data
    owners = world.geom_owners
    for name, joint in HANDLES.items():
        geoms = _part_geoms(world, name)
        assert len(geoms) == 1, name
        j = m.joint(joint).id
        body = int(m.jnt_bodyid[j])
        assert world.objects[name] == mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)
        drawer = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body and m.geom_group[g] == 1]
        # the handle sticks out of the drawer's face, toward +y (the drawer opens along +y here)
        assert geoms[0] == max(drawer, key=lambda g: d.geom_xpos[g][1])
        rest = [g for g in drawer if g != geoms[0]]
        assert rest and all(world.geom_to_object[g] == "wooden cabinet" for g in rest)
        assert owners[geoms[0]] == "wooden cabinet"             # whole-object geometry keeps it
    knob = _part_geoms(world, "stove knob")
    hinge = int(m.jnt_bodyid[m.joint("flat_stove_1_button").id])
    assert knob and all(int(m.geom_bodyid[g]) == hinge for g in knob)
    assert all(owners[g] == "stove" for g in knob)


def test_part_masks_lie_on_their_geoms_and_partition_the_image(world):
    from perception.backproject import backproject_pixels

    frame = world.render("front", 320, 240)
    cam = world.camera("front", 320, 240)
    masks = world.object_masks(frame)
    assert set(masks) == set(world.objects)
    stack = np.stack(list(masks.values()))
    assert stack.sum(0).max() == 1                             # no pixel has two owners
    for name in [*HANDLES, "stove knob"]:
        mask = masks[name]
        assert mask.sum() > 50, name
        v, u = np.nonzero(mask)
        pts = backproject_pixels(frame["depth"], cam.K, cam.T_world_cam, np.stack([u, v], 1))
        boxes = [_geom_box(world, g) for g in _part_geoms(world, name)]
        lo = np.min([b[0] for b in boxes], axis=0) - 0.004
        hi = np.max([b[1] for b in boxes], axis=0) + 0.004
        inside = np.all((pts >= lo) & (pts <= hi), axis=1)
        assert inside.mean() > 0.99, (name, inside.mean())


def test_oracle_keypoints_of_a_handle_follow_its_drawer(world):
    from perception.pipeline import PerceptionConfig, perceive

    # warn: the opened top drawer hides the middle drawer's handle from the front camera
    cfg = PerceptionConfig(cameras=["front"], workspace_bounds=world.workspace_bounds, on_missing="warn")
    name = "wooden cabinet top drawer handle"

    def look():
        frames = {"front": world.render("front", 320, 240)}
        return perceive(frames, {"front": world.camera("front", 320, 240)}, cfg,
                        objects=dict(world.objects), geom_to_object=world.geom_to_object)

    kp = look()
    (g,) = _part_geoms(world, name)
    lo, hi = _geom_box(world, g)
    pts = kp.xyz[kp.indices(name)]
    assert len(pts) >= 1 and np.all((pts >= lo - 0.005) & (pts <= hi + 0.005))
    before = np.asarray(kp.centres[name])
    m, d = world.model, world.data
    state = world.physics_state()
    d.qpos[m.jnt_qposadr[m.joint(HANDLES[name]).id]] = -0.15     # LIBERO's "open": q < -0.14
    mujoco.mj_forward(m, d)
    try:
        moved = np.asarray(look().centres[name]) - before
    finally:
        world.set_physics_state(state)
    np.testing.assert_allclose(moved, [0.0, 0.15, 0.0], atol=0.01)

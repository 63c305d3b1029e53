"""The LIBERO world behind the world seam: names, masks vs render, delta scale, success wiring.

Needs the benchmark (``make setup`` / ``make test`` install it); without it these tests fail with
the install command, they do not skip. One world (libero_spatial/0) is built per module
(~10-20 s on 2 cores); the full expert episode is slow-marked.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from sim.libero import PERTURBATIONS, parse_task, require_libero


@pytest.fixture(scope="module")
def world():
    require_libero()  # not installed: an ImportError naming the install command
    os.environ.setdefault("MUJOCO_GL", "egl")
    from sim.libero import factory

    w = factory("libero_spatial/0", "none", 0)
    yield w
    w.close()


def test_task_names_parse_without_libero():
    assert parse_task("libero_spatial/3") == ("libero_spatial", 3)
    assert parse_task("libero_spatial/3", "swap") == ("libero_spatial_swap", 3)
    assert parse_task("libero_spatial_swap/0") == ("libero_spatial_swap", 0)
    assert "swap" in PERTURBATIONS
    with pytest.raises(ValueError, match="unknown LIBERO task"):
        parse_task("libero_spatial")
    with pytest.raises(ValueError, match="unknown perturbation"):
        parse_task("libero_spatial/0", "color")


def test_registry_lists_tasks_and_builds_lazily():
    require_libero()  # not installed: an ImportError naming the install command
    import sim.libero as lib
    from sim.world import WORLDS, world_for

    lib.register()
    lib.register()                                   # idempotent
    names = lib.tasks()
    assert [f"libero_spatial/{i}" for i in range(10)] == [n for n in names if n.startswith("libero_spatial/")]
    assert "libero_spatial_swap/9" in names
    assert world_for("libero_spatial/4") is WORLDS["libero"]


def test_world_protocol_names_and_observation(world):
    from sim.libero.world import ACTION_SPACE, KIND_BOWL, MAX_OBJECTS
    from sim.world import World

    assert isinstance(world, World)
    assert world.action_space is ACTION_SPACE and world.action_space.kind == "ee_delta"
    assert world.task.name == "libero_spatial/0"
    assert "between the plate and the ramekin" in world.task.instruction
    assert set(world.task.targets) == {"bowl", "plate"}
    # the goal's bowl is LIBERO's akita_black_bowl_1, but the readable name comes from the
    # layout (numbered by position), so it does not give the target away
    assert world.libero_names[world.task.targets["bowl"]] == "akita_black_bowl_1"
    assert {"black bowl 1", "black bowl 2", "plate", "ramekin", "cookie box"} <= set(world.objects)
    obs = world.observation()
    assert obs["qpos"].shape == (7,) and obs["gripper"].shape == (1,) and obs["ee_pos"].shape == (3,)
    assert obs["objects"].shape == (MAX_OBJECTS, 4) and obs["object_mask"].shape == (MAX_OBJECTS,)
    assert obs["objects"][0, 3] == KIND_BOWL and obs["objects"][1, 3] == KIND_BOWL
    np.testing.assert_allclose(obs["objects"][0, :3], world.object_position("black bowl 1"), atol=1e-5)
    assert 0.9 < world.gripper_opening(obs) <= 1.0            # settled with the gripper open
    assert world.init_index == 0 and world.task.horizon == 220


def test_robot_base_is_measured_from_the_model(world):
    """LIBERO's robot does not stand at the world origin: robosuite mounts robot0_base at about
    (-0.66, 0, 0.91), facing +x, and the world reads it from the model."""
    base = world.robot_base
    body = world.model.body("robot0_base").id
    np.testing.assert_array_equal(base.position, world.data.xpos[body])
    np.testing.assert_allclose(base.position, [-0.66, 0.0, 0.912], atol=0.01)
    assert base.yaw == pytest.approx(0.0, abs=1e-6)


def test_masks_match_render_and_camera(world):
    frame = world.render("front", 160, 120)
    assert frame["rgb"].shape == (120, 160, 3) and frame["rgb"].dtype == np.uint8
    assert frame["depth"].dtype == np.float32 and frame["seg"].dtype == np.int32
    cam = world.camera("front", 160, 120)
    masks = world.object_masks(frame)
    for name in ("black bowl 1", "black bowl 2", "plate"):
        mask = masks[name]
        assert mask.sum() > 20, name
        # the object's origin projects into (or right next to) its own mask
        p = world.object_position(name)
        p_cam = np.linalg.inv(cam.T_world_cam) @ np.r_[p, 1.0]
        uv = (cam.K @ (p_cam[:3] / p_cam[2]))[:2]
        vs, us = np.nonzero(mask)
        assert np.min(np.hypot(us - uv[0], vs - uv[1])) < 4.0, name
        # depth of the mask's pixels is the distance along the camera axis, near the object's
        zs = frame["depth"][mask]
        assert abs(np.median(zs) - p_cam[2]) < 0.1, name
    # every segmented geom of an object belongs to a body of that object
    body_of = {n: mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, b) for n, b in world.objects.items()}
    for g, name in list(world.geom_to_object.items())[:50]:
        b = int(world.model.geom_bodyid[g])
        while b > 0 and b != body_of[name]:
            b = int(world.model.body_parentid[b])
        assert b == body_of[name]


def test_delta_scale_is_measured(world):
    from sim.libero.world import DELTA_SCALE, measure_delta_scale

    scale = measure_delta_scale(world, magnitude=0.5, steps=20, skip=8)
    np.testing.assert_allclose(scale, DELTA_SCALE, rtol=0.06)
    # the adapter's model: a chunk's EE path is the start plus the cumulative sum of scale * a
    world.reset(0)
    a = np.zeros(7)
    a[:3] = [0.4, -0.3, 0.2]
    a[-1] = -1.0
    for _ in range(4):                               # get moving (OSC lag)
        world.step(a)
    start = world.ee_position()
    for _ in range(12):
        world.step(a)
    predicted = start + 12 * DELTA_SCALE * a[:3]
    assert np.linalg.norm(world.ee_position() - predicted) < 0.015
    world.reset(0)


def _place(world, name: str, xyz) -> None:
    """Teleport object ``name`` (free joint) to ``xyz`` and let it settle."""
    m, d = world.model, world.data
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, world.objects[name])
    adr = m.jnt_qposadr[m.body_jntadr[b]]
    d.qpos[adr:adr + 3] = xyz
    d.qvel[m.jnt_dofadr[m.body_jntadr[b]]:m.jnt_dofadr[m.body_jntadr[b]] + 6] = 0.0
    mujoco.mj_forward(m, d)
    for _ in range(15):
        world.step(world.action_space.open_gripper(np.zeros(7)))


def test_success_is_the_benchmarks_check(world):
    world.reset(0)
    assert not world.success() and world.outcome() == {"grasped": None, "placed_on": None}
    target, plate = world.task.targets["bowl"], world.task.targets["plate"]
    other = next(n for n in world.objects if n.startswith("black bowl") and n != target)
    p = world.object_position(plate)
    _place(world, other, p + [0.0, 0.0, 0.03])       # the wrong bowl on the plate
    assert not world.success() and not world.inner._check_success()
    world.reset(0)
    _place(world, target, p + [0.0, 0.0, 0.03])
    assert world.success() and world.inner._check_success()
    # with other targets, the same On predicate on those objects
    world.reset(0, targets={"bowl": other, "plate": plate})
    _place(world, other, p + [0.0, 0.0, 0.03])
    assert world.success() and not world.inner._check_success()
    world.reset(0)


def test_physics_state_round_trip(world):
    world.reset(1)
    s0 = world.physics_state()
    a = np.zeros(7)
    a[0] = 0.5
    for _ in range(5):
        world.step(a)
    moved = world.observation()["ee_pos"]
    world.set_physics_state(s0)
    np.testing.assert_allclose(world.data.qpos, s0["qpos"])
    assert np.linalg.norm(world.observation()["ee_pos"] - moved) > 0.01
    world.reset(0)


def test_rays_look_past_the_robot(world):
    """A ray down through the hand: with the robot skipped it meets what lies under the hand (the
    table or an object, well below it), not the hand itself (the expert read its own hovering
    hand as a drawer wall before ``sim.libero.rays``)."""
    from sim.libero.rays import height_under, robot_bodies

    world.reset(0)
    ee = world.ee_position()
    robot = robot_bodies(world.model)
    assert robot and all(b > 0 for b in robot)
    seen_hand = height_under(world.model, world.data, ee[:2], ee[2] + 0.3, set())
    past_hand = height_under(world.model, world.data, ee[:2], ee[2] + 0.3, robot)
    assert seen_hand is not None and seen_hand > ee[2] - 0.12   # the fingers hang ~10 cm under the EE site
    assert past_hand is not None and past_hand < ee[2] - 0.15
    assert past_hand == pytest.approx(height_under(world.model, world.data, ee[:2], ee[2] - 0.13, set()), abs=1e-6)


@pytest.mark.slow
def test_expert_places_the_goal_bowl(world):
    from sim.libero.expert import LiberoExpert

    world.reset(0)
    ex = LiberoExpert(world)
    for _ in range(world.task.horizon):
        world.step(ex.act())
        ex.observe()
        if ex.done:
            break
    assert ex.failed is None and world.success()
    assert world.outcome() == {"grasped": world.task.targets["bowl"], "placed_on": "plate"}


@pytest.mark.slow
def test_expert_demo_writes_the_project_layout(world, tmp_path):
    from sim.demos import load_demos, record_demo
    from sim.libero.demos import LiberoDemoConfig, merge_demo_files, write_libero_demos
    from sim.libero.expert import LiberoExpert

    d = record_demo(world, LiberoExpert(world), 2, "goal")
    d.task, d.init_state = "libero_spatial/0", world.init_index
    assert d.success
    cfg = LiberoDemoConfig(tasks=["libero_spatial/0"], episodes=1, seed=2)
    assert write_libero_demos(tmp_path / "a.hdf5", [d], cfg) == 1
    assert merge_demo_files([tmp_path / "a.hdf5", tmp_path / "a.hdf5"], tmp_path / "m.hdf5") == 2
    meta, demos = load_demos(tmp_path / "m.hdf5")
    assert meta["env_args"]["type"] == "libero" and meta["n_demos"] == 2
    g = demos[1]
    assert g["attrs"]["task"] == "libero_spatial/0" and g["attrs"]["init_state"] == 2
    assert g["actions"].shape[1] == 7 and g["obs"]["objects"].shape[1:] == (8, 4)
    world.reset(0)


def test_vls_demos_reads_a_libero_task_or_suite(capsys):
    require_libero()  # not installed: an ImportError naming the install command
    from vls.cli import main

    assert main(["demos", "--task", "libero_spatial", "--episodes", "2", "--print-config"]) == 0
    printed = capsys.readouterr().out
    assert all(f"- libero_spatial/{i}\n" in printed for i in range(10)) and "targets: goal" in printed
    assert main(["demos", "--task", "libero_spatial/12", "--print-config"]) == 2
    assert "libero_spatial/12" in capsys.readouterr().err


@pytest.mark.slow
def test_vls_demos_records_a_libero_task(tmp_path, capsys):
    require_libero()  # not installed: an ImportError naming the install command
    from vls.cli import main

    out = tmp_path / "demos"
    assert main(["demos", "--task", "libero_spatial/1", "--episodes", "1", "--out", str(out)]) == 0
    summary = __import__("json").loads((out / "summary.json").read_text())
    assert summary["per_task"]["libero_spatial/1"]["n"] == 1
    assert "libero_spatial/1" in capsys.readouterr().out and (out / "demos.hdf5").exists()


def test_pro_task_variants_say_their_own_instruction():
    """LIBERO-PRO's ``_task`` variant of libero_goal/0 opens the bottom drawer, and its benchmark
    entry still reads "open the middle drawer": its instruction is its BDDL's ``:language``. The
    base suite's is the benchmark's (its ``:language`` says "the middle layer of the drawer")."""
    require_libero()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from sim.libero.world import LiberoWorld

    w = LiberoWorld("libero_goal_task", 0)
    try:
        assert w.bench_task.language == "open the middle drawer of the cabinet"
        assert w.task.instruction == "open the bottom drawer of the cabinet"
        assert w._goal() == [["open", "wooden_cabinet_1_bottom_region"]]
    finally:
        w.close()
    base = LiberoWorld("libero_goal", 0)
    try:
        assert base.task.instruction == "open the middle drawer of the cabinet"
    finally:
        base.close()

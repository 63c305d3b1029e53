"""TabletopEnv API (docs/INTERFACES.md), determinism, bad input and success checks."""

import mujoco
import numpy as np
import pytest

from sim import MAX_OBJECTS, PERTURBATIONS, TASKS, make_env
from sim.scene import TRAIN_REGION


def _ik(env, target, iters=60):
    """Damped least-squares IK on a copy of the state: joint angles putting the TCP at ``target``
    pointing down."""
    m = env.model
    d = mujoco.MjData(m)
    d.qpos[:] = env.data.qpos
    site = m.site("ee").id
    R_goal = np.diag([1.0, -1.0, -1.0])
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for _ in range(iters):
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        R = d.site_xmat[site].reshape(3, 3)
        err_p = target - d.site_xpos[site]
        err_r = 0.5 * sum(np.cross(R[:, i], R_goal[:, i]) for i in range(3))
        mujoco.mj_jacSite(m, d, jp, jr, site)
        J = np.vstack([jp, jr])[:, :7]
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), np.r_[err_p, err_r])
        d.qpos[:7] += dq
    return d.qpos[:7].copy()


def _move(env, target, grip, steps=10):
    q_goal = _ik(env, np.asarray(target, dtype=float))
    q_start = env.arm_qpos()
    for k in range(1, steps + 1):
        env.step(np.r_[q_start + (q_goal - q_start) * k / steps, grip])


def test_observation_matches_the_interface():
    env = make_env("place_cube", perturbation="none", seed=0)
    obs = env.reset(seed=3)
    shapes = {"qpos": (7,), "gripper": (1,), "ee_pos": (3,), "objects": (MAX_OBJECTS, 4),
              "object_mask": (MAX_OBJECTS,)}
    assert {k: v.shape for k, v in obs.items()} == shapes
    assert all(v.dtype == np.float32 for v in obs.values())
    assert obs["object_mask"].tolist() == [1, 1, 1, 1, 1, 0]
    assert obs["objects"][:, 3].tolist() == [0, 0, 0, 1, 1, 0]
    assert env.objects == {"red cube": "red_cube", "green cube": "green_cube", "blue cube": "blue_cube",
                           "green plate": "green_plate", "blue plate": "blue_plate"}
    assert env.control_dt == pytest.approx(0.1) and env.model.opt.timestep == pytest.approx(0.002)
    assert obs["gripper"][0] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(obs["ee_pos"], env.ee_position(), atol=1e-6)
    for k in range(5):
        x, y = obs["objects"][k, :2]
        assert TRAIN_REGION.contains(x, y)
    assert env.task.instruction == "put the red cube on the green plate"
    assert set(env.geom_to_object.values()) >= {"robot", "table", "red cube", "green plate"}


def test_reset_is_deterministic_and_seeds_differ():
    a = make_env("touch_cube", seed=7)
    b = make_env("touch_cube", seed=0)
    obs_b = b.reset(seed=7)
    np.testing.assert_array_equal(a.observation()["objects"], obs_b["objects"])
    for _ in range(3):
        action = np.r_[a.arm_qpos() + 0.05, 0.5]
        oa, ob = a.step(action), b.step(action)
    np.testing.assert_array_equal(oa["qpos"], ob["qpos"])
    assert not np.allclose(b.reset(seed=8)["objects"], obs_b["objects"])


def test_bad_names_and_actions_are_explained():
    with pytest.raises(ValueError, match="unknown task 'nope'; choose from"):
        make_env("nope")
    with pytest.raises(ValueError, match=r"unknown perturbation 'wind'; choose from \['color'"):
        make_env("touch_cube", perturbation="wind")
    env = make_env("touch_cube")
    with pytest.raises(ValueError, match="8 entries"):
        env.step(np.zeros(7))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.full(8, np.nan))
    with pytest.raises(ValueError, match="choose from"):
        env.reset(targets="purple cube")


def test_targets_can_be_chosen_and_drawn():
    env = make_env("place_cube", seed=1, targets={"cube": "blue cube", "plate": "blue plate"})
    assert env.task.instruction == "put the blue cube on the blue plate"
    assert env.task.target == "blue cube"
    env.reset(targets="green cube")
    assert env.task.targets == {"cube": "green cube", "plate": "green plate"}
    drawn = {make_env("touch_cube", seed=s, targets="random").task.target for s in range(12)}
    assert drawn == set(TASKS["touch_cube"].ROLES["cube"])


def test_touching_the_target_cube_succeeds_and_a_wrong_cube_fails():
    env = make_env("touch_cube", seed=2)
    for name, expect in (("red cube", True), ("green cube", False)):
        env.reset(seed=2)
        top = env.object_position(name) + np.array([0, 0, 0.1])
        _move(env, top, 0.0)
        _move(env, top - np.array([0, 0, 0.085]), 0.0)
        assert env.outcome() == {"touched": name}
        assert env.success() is expect
        assert env.warnings() == {}


def test_place_success_when_cube_rests_released_on_the_plate():
    env = make_env("place_cube", seed=4)
    assert not env.success()
    plate = env.object_position("green plate")
    m, d = env.model, env.data
    adr = m.jnt_qposadr[m.body_jntadr[m.body("red_cube").id]]
    d.qpos[adr:adr + 3] = plate + np.array([0, 0, 0.004 + 0.02 + 0.002])
    d.qvel[:] = 0
    mujoco.mj_forward(m, d)
    for _ in range(5):
        env.step(env.last_action)
    assert env.success()
    assert env.outcome() == {"grasped": None, "placed_on": None}


def test_pick_and_place_with_the_gripper_reports_outcome():
    env = make_env("place_cube", seed=4)
    cube = env.object_position("red cube")
    yaw = np.arctan2(env.object_rotation("red cube")[1, 0], env.object_rotation("red cube")[0, 0])
    del yaw  # the gripper closes square on the small yaw jitter
    _move(env, cube + [0, 0, 0.12], 1.0)
    _move(env, cube + [0, 0, 0.005], 1.0)
    for _ in range(4):
        env.step(np.r_[env.arm_qpos(), 0.0])
    _move(env, cube + [0, 0, 0.15], 0.0)
    assert env.first_grasped == "red cube"
    plate = env.object_position("green plate")
    _move(env, plate + [0, 0, 0.15], 0.0, steps=15)
    _move(env, plate + [0, 0, 0.035], 0.0)
    for _ in range(3):
        env.step(np.r_[env.arm_qpos(), 1.0])
    _move(env, plate + [0, 0, 0.15], 1.0)
    for _ in range(5):
        env.step(env.last_action)
    assert env.outcome() == {"grasped": "red cube", "placed_on": "green plate"}
    assert env.success()
    assert env.warnings() == {}


@pytest.mark.parametrize("perturbation", sorted(PERTURBATIONS))
def test_state_round_trip(perturbation):
    env = make_env("touch_cube", perturbation=perturbation, seed=5)
    env.step(np.r_[env.arm_qpos() + 0.1, 0.3])
    state = env.get_state()
    obs = env.observation()
    other = make_env("touch_cube", perturbation=perturbation, seed=5)
    other.set_state(state)
    for k, v in other.observation().items():
        np.testing.assert_allclose(v, obs[k], atol=1e-12)

"""Model test in the spirit of MuJoCo Playground: every task x perturbation scene compiles and
steps 2 s under random actions with no MuJoCo warning and no NaN."""

import mujoco
import numpy as np
import pytest

from sim import PERTURBATIONS, TASKS, make_env, robot


@pytest.mark.parametrize("perturbation", sorted(PERTURBATIONS))
@pytest.mark.parametrize("task", sorted(TASKS))
def test_scene_compiles_and_steps_under_random_actions(task, perturbation):
    rng = np.random.default_rng(0)
    for seed in (0, 1):
        env = make_env(task, perturbation=perturbation, seed=seed)
        xml = env.scene_xml()
        assert mujoco.MjModel.from_xml_string(xml).nbody == env.model.nbody
        steps = int(round(2.0 / env.control_dt))
        for k in range(steps):
            if k % 5 == 0:   # a new random posture every 0.5 s, random gripper every step
                q = rng.uniform(robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1])
            obs = env.step(np.r_[q, rng.uniform()])
        assert env.warnings() == {}, (task, perturbation, seed)
        for key, value in obs.items():
            assert np.all(np.isfinite(value)), key
        assert np.all(np.isfinite(env.data.qacc))


def test_objects_stay_on_the_table_when_left_alone():
    for task in TASKS:
        env = make_env(task, perturbation="distractor", seed=3)
        start = {n: env.object_position(n) for n in env.objects}
        for _ in range(10):
            env.step(env.last_action)
        for name, pos in start.items():
            np.testing.assert_allclose(env.object_position(name), pos, atol=2e-3, err_msg=name)


def test_a_cube_dropped_tilted_and_spinning_onto_a_plate_lands_on_it():
    """Released cubes land tilted and spinning; none may be fired off the plate. With a
    cylinder plate geom, MuJoCo's multi-point box-cylinder contacts threw 13% of these drops
    off at 1-3 m/s (a phantom contact ~9 cm deep)."""
    env = make_env("place_cube", seed=1003)
    m, d = env.model, env.data
    joint = m.body_jntadr[m.body(env.objects["red cube"]).id]
    dofs, qpos_adr = m.jnt_dofadr[joint], m.jnt_qposadr[joint]
    plate = env.object_position("green plate")
    rng = np.random.default_rng(1)
    start_qpos, start_qvel = d.qpos.copy(), d.qvel.copy()
    fastest = []
    for _ in range(60):
        d.qpos[:], d.qvel[:] = start_qpos, start_qvel
        quat = np.zeros(4)
        mujoco.mju_euler2Quat(quat, np.r_[rng.normal(0, 0.3, 2), rng.uniform(-np.pi, np.pi)], "xyz")
        offset = rng.uniform(-0.05, 0.05, 2)
        d.qpos[qpos_adr:qpos_adr + 7] = np.r_[plate[:2] + offset, 0.035 + rng.uniform(0, 0.04), quat]
        d.qvel[dofs:dofs + 6] = np.r_[rng.normal(0, 0.05, 2), -rng.uniform(0, 0.8), rng.normal(0, 3, 3)]
        mujoco.mj_forward(m, d)
        speed = 0.0
        for _ in range(300):  # 0.6 s
            mujoco.mj_step(m, d)
            speed = max(speed, float(np.linalg.norm(d.qvel[dofs:dofs + 2])))
        fastest.append(speed)
    assert max(fastest) < 1.0, f"{sum(s >= 1.0 for s in fastest)} of 60 drops fired the cube off"

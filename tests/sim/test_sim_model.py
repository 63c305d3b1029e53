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

"""Scripted expert on the real tabletop: a few seeded episodes of each task succeed."""

import numpy as np
import pytest

from sim import make_env, robot
from sim.expert import ExpertConfig, ScriptedExpert


def _run(env, expert, seed, targets):
    env.reset(seed=seed, targets=targets)
    expert.reset()
    actions = []
    while not expert.done and len(actions) < env.task.horizon:
        actions.append(expert.act())
        env.step(actions[-1])
        expert.observe()
    return np.array(actions)


@pytest.mark.parametrize("perturbation", ["none", "distractor"])
def test_touch_succeeds_on_each_cube(perturbation):
    env = make_env("touch_cube", perturbation=perturbation, seed=0)
    expert = ScriptedExpert(env)
    for seed, target in enumerate(["red cube", "green cube", "blue cube"]):
        actions = _run(env, expert, seed, target)
        assert expert.failed is None and expert.done
        assert env.success(), (seed, target, env.outcome())
        assert env.outcome() == {"touched": target}
        assert 20 <= len(actions) <= 50  # ~2-5 s at 10 Hz
        assert np.all(actions[:, 7] == 0.0)  # touches with closed fingers


def test_place_succeeds_and_actions_respect_limits():
    env = make_env("place_cube", seed=0)
    cfg = ExpertConfig()
    expert = ScriptedExpert(env, cfg)
    for seed, targets in [(0, {"cube": "blue cube", "plate": "green plate"}),
                          (1, {"cube": "red cube", "plate": "blue plate"})]:
        actions = _run(env, expert, seed, targets)
        assert env.success(), (seed, targets, env.outcome(), expert.phase)
        assert env.outcome() == {"grasped": targets["cube"], "placed_on": targets["plate"]}
        q = np.vstack([robot.HOME_QPOS, actions[:, :7]])
        assert np.all(np.abs(np.diff(q, axis=0)) <= cfg.ik.max_joint_velocity * cfg.ik.dt + 1e-6)
        assert np.all(q >= robot.JOINT_LIMITS[:, 0]) and np.all(q <= robot.JOINT_LIMITS[:, 1])
        assert set(np.unique(actions[:, 7])) <= {0.0, cfg.grasp_open, 1.0}
        assert 60 <= len(actions) <= 130


def test_phase_budget_failure_is_reported():
    env = make_env("place_cube", seed=0)
    expert = ScriptedExpert(env, ExpertConfig(phase_steps=3))
    _run(env, expert, 0, "random")
    assert expert.done and expert.phase == "failed"
    assert "approach" in expert.failed and not env.success()


def test_bad_expert_config():
    with pytest.raises(ValueError, match="grasp_open"):
        ExpertConfig(grasp_open=1.5)


def test_nearest_grasp_yaw_gives_one_wrist_mode():
    """"roomy" turns the wrist by ~90 degrees on some scenes; "nearest" never does, and still places."""
    env = make_env("place_cube", seed=0)
    roomy, nearest = ScriptedExpert(env), ScriptedExpert(env, ExpertConfig(grasp_yaw="nearest"))
    flipped = 0
    for seed in range(6):
        _run(env, roomy, seed, "random")
        flipped += abs(roomy.yaw) > np.pi / 4
        _run(env, nearest, seed, "random")
        assert env.success(), (seed, env.outcome(), nearest.phase)
        assert abs(nearest.yaw) <= 0.25 + 1e-9  # the cube's own yaw range (sim.scene)
    assert flipped >= 1
    with pytest.raises(ValueError, match="grasp_yaw"):
        ExpertConfig(grasp_yaw="diagonal")

"""Minimal base-policy rollout in the task world (vls/policies/rollout.py)."""

import numpy as np
import pytest
import torch

from sim import make_env
from vls.policies import PolicyConfig, make_policy
from vls.policies.rollout import chosen_target, run_base_episode, valid_behavior

TINY = dict(down_dims=[16, 32], obs_hidden=32, cond_dim=32, token_dim=16, time_embed_dim=16, num_train_steps=20,
            num_inference_steps=3)


def home_policy():
    """Untrained tiny policy whose normalizer pins every action to the ready pose."""
    from sim import robot

    torch.manual_seed(0)
    p = make_policy(PolicyConfig(**TINY)).eval()
    home = torch.as_tensor(np.r_[robot.HOME_QPOS, 1.0], dtype=torch.float32)
    p.normalizer.action_low.copy_(home)
    p.normalizer.action_high.copy_(home)
    return p


def test_valid_behavior_and_targets_from_outcomes():
    assert valid_behavior("touch_cube", {"touched": "blue cube"})
    assert not valid_behavior("touch_cube", {"touched": None})
    assert valid_behavior("place_cube", {"grasped": "red cube", "placed_on": "blue plate"})
    assert not valid_behavior("place_cube", {"grasped": "red cube", "placed_on": None})
    assert chosen_target({"grasped": "red cube", "placed_on": "blue plate"}) == "red cube -> blue plate"
    assert chosen_target({"touched": None}) is None
    with pytest.raises(ValueError, match="cannot judge"):
        valid_behavior("x", {"other": 1})


def test_rollout_runs_chunks_until_the_budget_and_is_seeded():
    env = make_env("touch_cube", seed=0)
    policy = home_policy()
    a = run_base_episode(env, policy, seed=5, max_steps=10, n_action_steps=4)
    assert a.steps == 10 and a.chunks == 3 and len(a.chunk_ms) == 3
    assert not a.valid and a.outcome == {"touched": None} and a.target is None
    # holding the ready pose keeps the arm where it is
    assert np.allclose(env.arm_qpos(), policy.unnormalize(torch.zeros(1, 1, 8))[0, 0, :7].numpy(), atol=0.05)
    b = run_base_episode(env, policy, seed=5, max_steps=10, n_action_steps=4)
    assert (a.steps, a.outcome) == (b.steps, b.outcome)
    with pytest.raises(ValueError, match="n_action_steps"):
        run_base_episode(env, policy, seed=5, max_steps=4, n_action_steps=17)

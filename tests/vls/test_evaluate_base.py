"""Base-policy evaluation drives the runner's own loop with method "base" (no second loop)."""

import numpy as np
import torch

from vls.evaluation.base_policy import evaluate_cell
from vls.policies import PolicyConfig, make_policy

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


def test_base_cells_run_to_the_horizon_and_repeat_exactly():
    seen = []
    a = evaluate_cell(home_policy(), "touch_cube", "none", 2, seed=0, action_steps=4, progress=seen.append)
    # holding the ready pose touches nothing: every episode runs to the task's horizon
    assert a["n"] == 2 and len(seen) == 2 and a["valid_rate"] == 0.0 and a["named_success_rate"] == 0.0
    assert a["targets"] == {"(none)": 2} and a["mean_steps"] == 80 and a["num_steps"] == 3
    b = evaluate_cell(home_policy(), "touch_cube", "none", 2, seed=0, action_steps=4)
    assert a["episodes"] == b["episodes"]

"""Steering drives the project's real (here untrained, tiny) U-Net policies and EE adapter."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from vls.policies import PolicyConfig, make_policy
from vls.steering import SteeringConfig, resolve_method, steer

OBS = {
    "qpos": np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8], dtype=np.float32),
    "gripper": np.ones(1, dtype=np.float32),
    "ee_pos": np.array([0.4, 0.0, 0.3], dtype=np.float32),
    "objects": np.zeros((6, 4), dtype=np.float32),
    "object_mask": np.zeros(6, dtype=np.float32),
}


def tiny(kind):
    torch.manual_seed(0)
    pol = make_policy(PolicyConfig(kind=kind, horizon=8, down_dims=[16, 32], n_action_steps=4,
                                   num_inference_steps=4))
    pol.eval()
    pol.requires_grad_(False)
    return pol


@pytest.fixture(scope="module")
def adapter():
    from vls.policies.adapters import JointToEETrajectory

    return JointToEETrajectory()


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_base_method_reproduces_the_plain_policy_sampler(kind):
    pol = tiny(kind)
    base, _ = resolve_method("base", SteeringConfig(num_steps=4))
    got = steer(pol, pol.encode(OBS), None, None, base, generator=torch.Generator().manual_seed(5))
    want = pol.sample(OBS, 1, 4, generator=torch.Generator().manual_seed(5))
    assert torch.equal(got.chunk, want[0])


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_guidance_raises_the_reward_through_the_ee_adapter(kind, adapter):
    pol = tiny(kind)
    target = torch.tensor([0.5, 0.2, 0.1])

    def reach(traj):
        return -((traj - target) ** 2).sum(-1).mean(-1)

    cfg = SteeringConfig(batch_size=6, num_steps=4, fk=False, rbf=False, mcmc_steps=1,
                         select="sample")
    cond = pol.encode(OBS)
    plain = steer(pol, cond, reach, adapter, replace(cfg, guidance=False),
                  generator=torch.Generator().manual_seed(0))
    guided = steer(pol, cond, reach, adapter, replace(cfg, lambda_max=20.0),
                   generator=torch.Generator().manual_seed(0))
    assert guided.traj.shape == (6, 8, 3) and guided.chunk.shape == (8, 8)
    assert not guided.warnings and (guided.trace["guidance_norm"] > 0).all()
    assert guided.rewards.mean() > plain.rewards.mean()
    full, _ = resolve_method("vls", replace(cfg, num_steps=3))
    res = steer(pol, cond, reach, adapter, replace(full, lambda_max=20.0), generator=torch.Generator().manual_seed(1))
    assert torch.isfinite(res.particles).all() and res.trace["lambda"].shape == (3,)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_tabletop_preset_steers_the_unet_toward_a_reward_in_square_metres(kind, adapter):
    from vls.steering import load_preset

    pol = tiny(kind)
    target = torch.tensor([0.5, 0.2, 0.1])

    def reach(traj):  # the scale of the mock VLM's programs: -(distance in m)^2, ~ -0.01..-0.1
        return -((traj - target) ** 2).sum(-1).mean(-1)

    s, _ = load_preset("tabletop", ["steering.batch_size=4", "steering.num_steps=3",
                                    "steering.mcmc_steps=2"])
    cond = pol.encode(OBS)
    plain, _ = resolve_method("vls-no-grad", s)
    a = steer(pol, cond, reach, adapter, s, generator=torch.Generator().manual_seed(2))
    b = steer(pol, cond, reach, adapter, s, generator=torch.Generator().manual_seed(2))
    assert torch.equal(a.chunk, b.chunk) and not a.warnings
    unguided = steer(pol, cond, reach, adapter, plain, generator=torch.Generator().manual_seed(2))
    assert a.reward > unguided.reward
    x = pol.normalize(a.particles)
    assert x[..., :-1].abs().max() <= s.clip_output + 1e-6
    assert x[..., -1].abs().max() <= s.clip_gripper + 1e-6

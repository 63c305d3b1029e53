"""Guidance correction (Eq. 2 / Eq. 3), clipping, gradients through the adapter, bad rewards."""

import math

import pytest
import torch

from vls.steering.guidance import (
    clean_shift,
    clip_clean_shift,
    clip_correction,
    guidance_correction,
    normalized_reward,
    score_particles,
)
from vls.steering.toy import GaussianMixturePolicy, PlanarTrajectory


def _policy(kind, **kw):
    return GaussianMixturePolicy([[-0.5, 0.0], [0.5, 0.0]], [0.1, 0.1], [0.5, 0.5], kind=kind, **kw)


def test_eq2_diffusion_correction():
    pol = _policy("diffusion")
    g = torch.randn(3, 1, 2)
    k = 40
    corr = guidance_correction(pol, k, g, 7.0)
    torch.testing.assert_close(corr, -7.0 * math.sqrt(1 - pol.schedule.alpha_bar(k)) * g)


def test_eq3_flow_correction_adds_to_velocity():
    pol = _policy("flow")
    g = torch.randn(3, 1, 2)
    torch.testing.assert_close(guidance_correction(pol, 0.4, g, 7.0), 7.0 * g)


def test_clip_keeps_direction_and_bounds_rms():
    corr = torch.tensor([[[3.0, 4.0]], [[0.03, 0.04]]])
    out = clip_correction(corr, 1.0)
    rms = out.flatten(1).pow(2).mean(1).sqrt()
    assert rms[0].item() == pytest.approx(1.0)
    torch.testing.assert_close(out[1], corr[1])  # under the bound: unchanged
    torch.testing.assert_close(out[0] / out[0].norm(), corr[0] / corr[0].norm())
    assert clip_correction(corr, None) is corr


@pytest.mark.parametrize("kind, time", [("diffusion", 12), ("diffusion", 90), ("flow", 0.3)])
def test_x0_clip_bounds_the_shift_of_the_clean_estimate(kind, time):
    pol = _policy(kind)
    x = torch.randn(3, 1, 2, generator=torch.Generator().manual_seed(3))
    out = pol.model_output(x, time, None)
    corr = torch.tensor([[[40.0, -30.0]], [[0.001, 0.002]], [[-5.0, 0.0]]])
    clipped = clip_clean_shift(pol, corr, time, 0.05)
    est = (pol.schedule.predict_x0 if kind == "diffusion" else pol.schedule.predict_x1)
    shift = est(x, out + clipped, time) - est(x, out, time)  # the estimate really moves this much
    torch.testing.assert_close(shift, clean_shift(pol, clipped, time))
    rms = shift.flatten(1).pow(2).mean(1).sqrt()
    assert rms[0].item() == pytest.approx(0.05) and rms[2].item() == pytest.approx(0.05)
    torch.testing.assert_close(clipped[1], corr[1])  # small corrections pass unchanged
    torch.testing.assert_close(clipped[0] / clipped[0].norm(), corr[0] / corr[0].norm())
    assert clip_clean_shift(pol, corr, time, None) is corr


def test_gradient_runs_through_unnormalize_and_adapter():
    # unnormalize(x) = 2x + 1, adapter pads, R = -|traj - p|^2  =>  dR/dx = -2 * 2 (2x + 1 - p)
    pol = _policy("diffusion", scale=2.0, offset=1.0)
    p = torch.tensor([0.3, -0.2, 0.0])
    reward = normalized_reward(pol, PlanarTrajectory(), lambda tr: -((tr - p) ** 2).sum(-1).mean(-1))
    x = torch.randn(4, 1, 2, generator=torch.Generator().manual_seed(0))
    s = score_particles(pol, x, 20, pol.encode(), reward, score_on="noisy", need_reward=True,
                        need_grad=True)
    assert s.error is None
    torch.testing.assert_close(s.grad, -4.0 * (2 * x + 1 - p[:2]))
    torch.testing.assert_close(s.out, pol.model_output(x, 20, pol.encode()))


def test_x0_scoring_differentiates_through_the_network():
    pol = _policy("flow")
    reward = normalized_reward(pol, PlanarTrajectory(), lambda tr: tr[..., 0].sum(-1))
    x = torch.randn(5, 1, 2, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    s = score_particles(pol, x, 0.5, pol.encode(), reward, score_on="x0", need_reward=True,
                        need_grad=True)
    h = 1e-6
    e = torch.zeros_like(x)
    e[..., 0] = h
    fd = []
    for sign in (1, -1):
        xs = x + sign * e
        fd.append(pol.schedule.predict_x1(xs, pol.model_output(xs, 0.5, None), 0.5)[:, 0, 0])
    torch.testing.assert_close(s.grad[..., 0, 0], (fd[0] - fd[1]) / (2 * h), rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("kind, time", [("diffusion", 30), ("flow", 0.4)])
def test_x0_direct_scores_the_clean_estimate_with_the_network_held_constant(kind, time):
    # R = sum of x̂0[..., 0]; with ε (or v) constant, dx̂0/dx_k = 1/sqrt(ᾱ_k) (dx̂1/dx_t = 1)
    pol = _policy(kind)
    reward = normalized_reward(pol, PlanarTrajectory(), lambda tr: tr[..., 0].sum(-1))
    x = torch.randn(5, 1, 2, generator=torch.Generator().manual_seed(2), dtype=torch.float64)
    s = score_particles(pol, x, time, pol.encode(), reward, score_on="x0_direct",
                        need_reward=True, need_grad=True)
    out = pol.model_output(x, time, None)
    x0 = (pol.schedule.predict_x0(x, out, time) if kind == "diffusion"
          else pol.schedule.predict_x1(x, out, time))
    torch.testing.assert_close(s.reward, x0[:, 0, 0])
    slope = 1 / math.sqrt(pol.schedule.alpha_bar(time)) if kind == "diffusion" else 1.0
    torch.testing.assert_close(s.grad[..., 0], torch.full_like(s.grad[..., 0], slope))
    torch.testing.assert_close(s.grad[..., 1], torch.zeros_like(s.grad[..., 1]))
    scored = score_particles(pol, x, time, pol.encode(), reward, score_on="x0", need_reward=True,
                             need_grad=True)
    assert not torch.allclose(scored.grad, s.grad)  # the full x0 gradient includes the network


@pytest.mark.parametrize("bad", ["nan", "inf", "raise", "shape", "nan_grad"])
def test_bad_rewards_are_reported_not_raised(bad):
    pol = _policy("diffusion")

    def reward_fn(traj):
        r = -(traj**2).sum(-1).mean(-1)
        if bad == "nan":
            return torch.where(torch.arange(len(r)) == 2, torch.nan, r)
        if bad == "inf":
            return r + torch.tensor([0.0, float("-inf"), 0.0, 0.0])
        if bad == "raise":
            raise RuntimeError("index out of range in stage2_guidance")
        if bad == "shape":
            return r.mean()
        return r + torch.sqrt(0.0 * traj[..., 0]).sum(-1)  # forward finite (0), gradient 0·inf = NaN

    reward = normalized_reward(pol, PlanarTrajectory(), reward_fn)
    x = torch.randn(4, 1, 2, generator=torch.Generator().manual_seed(0))
    s = score_particles(pol, x, 10, pol.encode(), reward, score_on="noisy", need_reward=True,
                        need_grad=True)
    assert s.error is not None and s.grad is None and s.reward is None
    assert s.out.shape == x.shape
    if bad == "nan":
        assert "particle(s) [2]" in s.error
    if bad == "nan_grad":
        assert "gradient" in s.error

"""The analytic toy policies are exact: ε is the scaled score, v the conditional mean velocity."""

import math

import pytest
import torch

from vls.policies.base import DenoisingPolicy
from vls.steering import SteeringConfig, steer
from vls.steering.toy import GaussianMixturePolicy, PlanarTrajectory, tilted_mixture

MEANS, STDS, WEIGHTS = [[-0.5, 0.0], [0.5, 0.2]], [0.2, 0.1], [0.7, 0.3]


def _log_marginal(x, c, n):
    """log p of x = c·a + n·ε under the mixture, directly from the Gaussian densities."""
    out = []
    for mu, s, w in zip(MEANS, STDS, WEIGHTS, strict=True):
        var = c**2 * s**2 + n**2
        d = x - c * torch.tensor(mu, dtype=x.dtype)
        out.append(math.log(w) - 0.5 * x.shape[-1] * math.log(2 * math.pi * var)
                   - 0.5 * d.pow(2).sum(-1) / var)
    return torch.logsumexp(torch.stack(out), 0)


def test_toy_implements_the_denoising_protocol():
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS)
    assert isinstance(pol, DenoisingPolicy)
    assert (pol.horizon, pol.action_dim, pol.kind) == (1, 2, "diffusion")
    assert pol.encode().shape == (1, 1)


@pytest.mark.parametrize("k", [1, 30, 99])
def test_diffusion_eps_is_minus_scaled_score(k):
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS, kind="diffusion")
    ab = pol.schedule.alpha_bar(k)
    x = torch.randn(16, 1, 2, generator=torch.Generator().manual_seed(k), dtype=torch.float64)
    xg = x.clone().requires_grad_(True)
    (score,) = torch.autograd.grad(_log_marginal(xg[:, 0], math.sqrt(ab), math.sqrt(1 - ab)).sum(), xg)
    eps = pol.model_output(x, k, pol.encode())
    torch.testing.assert_close(eps, -math.sqrt(1 - ab) * score, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("t", [0.0, 0.3, 0.9])
def test_flow_velocity_matches_score_identity(t):
    # x_t = t a + (1-t) ε  =>  E[ε | x] = -(1-t) ∇log p_t(x) (Tweedie) and
    # E[a | x] = (x - (1-t) E[ε | x]) / t, so v = E[a - ε | x] follows from the score (t > 0).
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS, kind="flow")
    x = torch.randn(16, 1, 2, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    v = pol.model_output(x, t, pol.encode())
    if t == 0.0:  # x is pure noise: v = E[a] - x
        mean = sum(w * torch.tensor(m, dtype=torch.float64) for m, w in zip(MEANS, WEIGHTS, strict=True))
        torch.testing.assert_close(v[:, 0], mean - x[:, 0])
        return
    xg = x.clone().requires_grad_(True)
    (score,) = torch.autograd.grad(_log_marginal(xg[:, 0], t, 1 - t).sum(), xg)
    e_eps = -(1 - t) * score
    e_a = (x - (1 - t) * e_eps) / t
    torch.testing.assert_close(v, e_a - e_eps, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_plain_sampler_reproduces_the_prior_mode_share(kind):
    # deterministic samplers, many steps: the mode at x > 0 holds its prior weight (0.3)
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS, kind=kind)
    cfg = SteeringConfig(batch_size=4000, num_steps=100, guidance=False, fk=False, rbf=False,
                         mcmc_steps=1, eta=0.0, flow_noise=0.0, clip_x0=None, clip_output=None,
                         select="sample")
    res = steer(pol, pol.encode(), None, None, cfg, generator=torch.Generator().manual_seed(0))
    share = (res.particles[:, 0, 0] > 0).float().mean().item()
    assert abs(share - 0.3) < 0.03


def test_tilted_mixture_by_direct_integration():
    c = torch.tensor([1.5, -0.5])
    m, s, w = tilted_mixture(torch.tensor(MEANS), torch.tensor(STDS), torch.tensor(WEIGHTS), c)
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS)
    a = pol.sample_prior(200_000, torch.Generator().manual_seed(0))[:, 0].double()
    iw = torch.softmax(a @ c.double(), 0)
    torch.testing.assert_close((iw[:, None] * a).sum(0), (w[:, None] * m).sum(0), atol=5e-3, rtol=0)


def test_planar_adapter_pads_to_three():
    a = torch.tensor([[[1.0, 2.0]]])
    assert PlanarTrajectory()(a).tolist() == [[[1.0, 2.0, 0.0]]]

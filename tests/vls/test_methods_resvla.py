"""ResVLA (vls.methods.resvla): the DCT split is an orthogonal projection; the anchored flow
integrates from the anchor (one exact Euler step for a point-mass residual); bounds apply to the
action, not to the scaled residual."""

from __future__ import annotations

import pytest
import torch

from vls.methods.nets import dct_basis, from_modes, low_modes, low_pass
from vls.methods.resvla import AnchoredPolicy


def test_dct_basis_is_orthonormal():
    C = dct_basis(16)
    torch.testing.assert_close(C @ C.T, torch.eye(16), atol=1e-5, rtol=0)
    assert torch.allclose(C[0], C[0, 0].expand(16))  # mode 0 is the constant


@pytest.mark.parametrize("k", [1, 4, 16])
def test_low_pass_is_an_orthogonal_projection(k):
    g = torch.Generator().manual_seed(0)
    x, y = torch.randn(3, 16, 8, generator=g), torch.randn(3, 16, 8, generator=g)
    px = low_pass(x, k)
    torch.testing.assert_close(low_pass(px, k), px, atol=1e-5, rtol=0)  # idempotent
    torch.testing.assert_close((px * y).sum(), (x * low_pass(y, k)).sum(), atol=1e-3, rtol=1e-5)  # symmetric
    assert abs(float((px * (x - px)).sum())) < 1e-3  # the residual x_E is orthogonal to x_S
    torch.testing.assert_close(px.pow(2).sum() + (x - px).pow(2).sum(), x.pow(2).sum(), rtol=1e-5, atol=1e-3)
    if k == 16:
        torch.testing.assert_close(px, x, atol=1e-5, rtol=0)


def test_a_constant_chunk_is_all_low_frequency_and_modes_round_trip():
    x = torch.full((1, 16, 2), 0.3)
    torch.testing.assert_close(low_pass(x, 1), x, atol=1e-6, rtol=0)
    coeffs = torch.randn(2, 4, 3)
    torch.testing.assert_close(low_modes(from_modes(coeffs, 16), 4), coeffs, atol=1e-5, rtol=0)


class _Base:
    horizon, action_dim = 4, 2

    def unnormalize(self, x):
        return 10.0 * x


def test_anchored_flow_reaches_a_point_mass_target_from_the_anchor_in_one_step():
    from vls.steering import SteeringConfig, steer

    mu = torch.full((1, 4, 2), 0.2)
    target = torch.tensor([0.5, -0.1]).expand(1, 4, 2)
    sigma = 0.5

    def exact_velocity(w, t, cond):  # optimal v for a point mass at w1 = (target - mu) / sigma
        w1 = (target - mu) / sigma
        return (w1 - w) / (1 - t) if t < 1 else torch.zeros_like(w)

    flow = exact_velocity
    pol = AnchoredPolicy(_Base(), flow, mu, sigma, bound=None)
    cfg = SteeringConfig(batch_size=1, num_steps=1, guidance=False, fk=False, rbf=False, mcmc_steps=1,
                         flow_noise=0.0, clip_x0=None, clip_output=None)
    res = steer(pol, torch.zeros(1, 1), None, None, cfg, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(res.chunk, 10.0 * target[0], atol=1e-5, rtol=0)


def test_bounds_apply_to_the_action_not_to_the_scaled_residual():
    mu = torch.zeros(1, 4, 2)
    pol = AnchoredPolicy(_Base(), None, mu, 0.5, bound=torch.tensor([1.0, 0.2]))
    w = torch.full((1, 4, 2), 3.0)  # mu + 0.5 * 3 = 1.5
    out = pol.actions_n(w)
    assert torch.allclose(out[..., 0], torch.tensor(1.0)) and torch.allclose(out[..., 1], torch.tensor(0.2))
    torch.testing.assert_close(pol.actions_n(torch.full((1, 4, 2), 0.2)), torch.full((1, 4, 2), 0.1))

"""RBF repulsion (Eq. 6): direction away from the others, both kernels, degenerate copies."""

import pytest
import torch

from vls.steering.repulsion import mean_pairwise_distance, repulsion


@pytest.mark.parametrize("kernel", ["paper", "median"])
def test_repulsion_points_away_and_a_step_spreads_particles(kernel):
    x = torch.randn(8, 4, 2, generator=torch.Generator().manual_seed(0)) * 0.1
    g = repulsion(x, kernel=kernel)
    assert g.shape == x.shape
    before = mean_pairwise_distance(x)
    assert mean_pairwise_distance(x + 0.05 * g / g.flatten(1).norm(dim=1).max()) > before


def test_paper_kernel_matches_autograd_of_eq6():
    x = torch.randn(5, 3, 2, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    eps = 1e-3
    xg = x.clone().requires_grad_(True)
    flat = xg.flatten(1)
    d = (flat[:, None] - flat[None]).pow(2).sum(-1).add(torch.eye(5)).sqrt()  # eye: avoid sqrt(0)
    phi = ((1.0 / (d + eps)) * (1 - torch.eye(5))).sum()
    (grad,) = torch.autograd.grad(phi, xg)
    # phi counts each pair twice, so its gradient is 2x the per-particle gradient of Eq. 6
    torch.testing.assert_close(repulsion(x, kernel="paper", eps=eps), -grad / 2)


def test_identical_copies_and_single_particles_get_zero():
    a = torch.randn(1, 3, 2)
    assert torch.equal(repulsion(a), torch.zeros_like(a))
    x = torch.cat([a, a, a + 1.0])
    g = repulsion(x)
    assert torch.isfinite(g).all()
    assert torch.equal(repulsion(torch.cat([a, a]), kernel="median"), torch.zeros(2, 3, 2))

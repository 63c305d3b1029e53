"""FM-Steer (vls.methods.fm_steer): the Bellman backup's fixed point on a toy chain is the
discounted success return; the calibrated regularizer of Eq. 8; the lite refinement and the
carried-on chunk."""

from __future__ import annotations

import torch

from vls.methods.fm_steer import bellman_target, calibrated_regularizer, carry_on, mc_return, refine


def test_bellman_backup_on_a_chain_converges_to_the_discounted_success_return():
    n, gamma, n_exec = 6, 0.9, 8  # six chunks to success; reward 1 in the last one
    reward = torch.zeros(n)
    reward[-1] = 1.0
    done = torch.zeros(n, dtype=torch.bool)
    done[-1] = True
    nxt = torch.clamp(torch.arange(n) + 1, max=n - 1)
    q = torch.zeros(n)
    for _ in range(n + 2):
        q = bellman_target(reward, done, q[nxt], gamma)
    expected = gamma ** torch.arange(n - 1, -1, -1).float()
    torch.testing.assert_close(q, expected)
    steps_to_end = (n - torch.arange(n)) * n_exec  # control steps left at each chunk's start
    torch.testing.assert_close(mc_return(steps_to_end, n_exec, gamma), expected)
    # a demo that ends 3 steps into its last chunk gets the same return as a full chunk
    torch.testing.assert_close(mc_return(torch.tensor([3, 11]), n_exec, gamma), torch.tensor([1.0, 0.9]))


def test_calibrated_regularizer_pushes_ood_values_down_only_above_the_behavior_value():
    q_mu = torch.tensor([[0.5]])
    q_data = torch.tensor([0.4])
    above = torch.tensor([[0.8, 0.9]], requires_grad=True)
    reg = calibrated_regularizer(above, q_mu, q_data)
    torch.testing.assert_close(reg, torch.tensor(0.85 - 0.4))
    reg.backward()
    assert (above.grad > 0).all()
    below = torch.tensor([[0.1, 0.2]], requires_grad=True)
    reg = calibrated_regularizer(below, q_mu, q_data)
    torch.testing.assert_close(reg, torch.tensor(0.5 - 0.4))  # max(Q, Q^mu) = Q^mu: no push
    reg.backward()
    assert (below.grad == 0).all()


def test_refinement_with_the_exact_velocity_of_a_point_mass_lands_on_it():
    target = torch.linspace(-0.5, 0.5, 16 * 8).view(1, 16, 8)

    def lite(x, t, c):
        return (target - x) / (1 - t)

    g = torch.Generator().manual_seed(0)
    out = refine(lite, torch.zeros(1, 16, 8), torch.zeros(1, 4), 0.6, 2, g)
    torch.testing.assert_close(out, target, atol=1e-5, rtol=0)
    same = torch.randn(1, 16, 8)
    assert refine(lite, same, torch.zeros(1, 4), 1.0, 2, g) is same  # τ = 1: no refinement


def test_carry_on_shifts_by_the_executed_actions_and_holds_the_last():
    chunk = torch.arange(16.0)[:, None].expand(16, 2)
    rest = carry_on(chunk, 8)
    assert rest.shape == (16, 2)
    torch.testing.assert_close(rest[:8], chunk[8:])
    assert (rest[8:] == 15.0).all()

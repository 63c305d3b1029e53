"""FK bookkeeping on hand-computed weights: ESS, carried log-weights, multinomial vs systematic."""

import math

import pytest
import torch

from vls.steering.resampling import (
    effective_sample_size,
    multinomial_resample,
    normalized_weights,
    resample_indices,
    should_resample,
    systematic_resample,
    update_log_weights,
)


def test_ess_on_hand_computed_weights():
    # w = [1, 1, 2] / 4  =>  ESS = 1 / (1/16 + 1/16 + 1/4) = 8/3
    log_w = torch.log(torch.tensor([1.0, 1.0, 2.0])) + 5.0  # shift-invariant
    assert effective_sample_size(log_w).item() == pytest.approx(8 / 3, rel=1e-6)
    assert effective_sample_size(torch.zeros(7)).item() == pytest.approx(7.0)
    assert effective_sample_size(torch.tensor([0.0, -1e9, -1e9])).item() == pytest.approx(1.0)
    torch.testing.assert_close(normalized_weights(log_w), torch.tensor([0.25, 0.25, 0.5]))


def test_log_weights_are_carried_across_steps_without_resampling():
    rs = [torch.tensor([0.0, 1.0, 2.0]), torch.tensor([1.0, 1.0, 0.0]), torch.tensor([2.0, 0.0, 1.0])]
    tau = 0.5
    for potential, expected in [("difference", rs[2] / tau), ("immediate", sum(rs) / tau)]:
        log_w, r_prev = torch.zeros(3), torch.zeros(3)
        for r in rs:
            log_w, r_prev = update_log_weights(log_w, r, r_prev, tau=tau, potential=potential)
        torch.testing.assert_close(log_w, expected)
        torch.testing.assert_close(r_prev, rs[2])
    # the FK-steering issue-12 mistake (weights = latest incremental potential only) differs:
    assert not torch.allclose((rs[2] - rs[1]) / tau, rs[2] / tau)


def test_difference_potential_restarts_from_the_last_resample():
    # after a resample at reward r1 (log_w reset, r_prev kept), two more steps give (r3 - r1) / τ
    r1, r2, r3 = torch.tensor([1.0, 3.0]), torch.tensor([0.0, 2.0]), torch.tensor([4.0, -1.0])
    log_w, r_prev = update_log_weights(torch.zeros(2), r1, torch.zeros(2), tau=1.0)
    log_w = torch.zeros(2)  # resample
    for r in (r2, r3):
        log_w, r_prev = update_log_weights(log_w, r, r_prev, tau=1.0)
    torch.testing.assert_close(log_w, r3 - r1)


def test_systematic_copies_floor_or_ceil_and_both_are_unbiased():
    w = torch.tensor([0.05, 0.45, 0.3, 0.2, 0.0])
    B = len(w)
    gen = torch.Generator().manual_seed(0)
    sys_counts, mult_counts = [], []
    for _ in range(4000):
        sys_counts.append(torch.bincount(systematic_resample(w, gen), minlength=B))
        mult_counts.append(torch.bincount(multinomial_resample(w, gen), minlength=B))
    sys_counts, mult_counts = torch.stack(sys_counts).float(), torch.stack(mult_counts).float()
    floor, ceil = torch.floor(B * w), torch.ceil(B * w)
    assert ((sys_counts >= floor) & (sys_counts <= ceil)).all()
    assert (sys_counts[:, -1] == 0).all() and (mult_counts[:, -1] == 0).all()
    torch.testing.assert_close(sys_counts.mean(0), B * w, atol=0.05, rtol=0)
    torch.testing.assert_close(mult_counts.mean(0), B * w, atol=0.08, rtol=0)
    assert (sys_counts.var(0) < mult_counts.var(0))[:4].all()  # lower variance


def test_systematic_indices_are_sorted_and_in_range():
    w = torch.softmax(torch.randn(20, generator=torch.Generator().manual_seed(1)), 0)
    idx = systematic_resample(w, torch.Generator().manual_seed(2))
    assert idx.shape == (20,) and (idx[1:] >= idx[:-1]).all() and idx.max() < 20
    with pytest.raises(ValueError, match="multinomial"):
        resample_indices(w, "stratified", None)


def test_triggers():
    assert should_resample(0, 4.9, 10, trigger="ess", ess_threshold=0.5, interval=1)
    assert not should_resample(0, 5.0, 10, trigger="ess", ess_threshold=0.5, interval=1)
    fired = [i for i in range(9) if should_resample(i, math.inf, 10, trigger="interval",
                                                    ess_threshold=0.5, interval=3)]
    assert fired == [2, 5, 8]

"""The pure parts of ``vls bench latency``: the overlap measurement and the success table."""

import pytest

from vls.commands.bench_latency import overlap, phase_split, success_vs_latency


def test_overlap_counts_the_control_steps_the_robot_would_wait():
    fast = overlap([400.0, 400.0], exec_steps=8, control_dt=0.1)
    assert fast["sequential_wait_share"] == pytest.approx(4 / 12, abs=1e-4)  # waits the compute
    assert fast["overlapped_wait_share"] == 0.0 and fast["real_time_factor"] == 0.5
    slow = overlap([1000.0, 800.0], exec_steps=8, control_dt=0.1)
    assert slow["sequential_wait_share"] == pytest.approx(18 / 34, abs=1e-4)
    assert slow["overlapped_wait_share"] == pytest.approx(2 / 18, abs=1e-4)  # 200 ms over budget
    assert slow["chunks_that_wait_overlapped"] == 0.5


def test_phase_split_names_the_phases_and_the_rest():
    ph = phase_split({"steer/base_prediction": 60.0, "steer/reward": 20.0, "steer/resample": 1.0,
                      "steer/step": 5.0, "steer/final": 2.0})
    assert ph == {"network": 60.0, "reward+FK": 20.0, "repulsion": 0.0, "resampling": 1.0,
                  "other": 7.0}


def test_success_vs_latency_sums_cells_per_policy_and_method():
    rows = [{"task": "t", "perturbation": p, "method": m, "policy": "diffusion", "n": 10,
             "success_rate": s, "chunk_ms_median": ms}
            for p, m, s, ms in (("none", "vls", 0.9, 700.0), ("position", "vls", 0.8, 900.0),
                                ("none", "vls-mcmc-first", 1.0, 300.0))]
    table = success_vs_latency(rows, {"vls": {"ratio": 5.0}})
    by = {r["method"]: r for r in table}
    assert (by["vls"]["successes"], by["vls"]["episodes"], by["vls"]["cells"]) == (17, 20, 2)
    assert by["vls"]["episode_chunk_ms_median"] == 800.0 and by["vls"]["bench_ratio"] == 5.0
    assert by["vls-mcmc-first"]["bench_ratio"] is None

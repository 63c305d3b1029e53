"""compile_program / RewardProgram: per-particle semantics, inputs, trust mode, the pool."""

from __future__ import annotations

import json
import logging
import os
import signal
import time

import pytest
import torch
from conftest import K, T, corpus_files

from rewards import ProgramRejected, RewardProgram, compile_program
from rewards.pool import SandboxConfig, WorkerPool
from rewards.static_check import check_source, compile_checked

PAPER = corpus_files("valid")[0].read_text()      # v01: the paper's Appendix B example
TWO_STAGES = corpus_files("valid")[1].read_text()  # v02


@pytest.fixture(scope="module")
def paper_program(sandbox_pool):
    return compile_program(PAPER, K, T, pool=sandbox_pool)


def paper_fn():
    checked = check_source(PAPER)
    return compile_checked(checked, torch)["stage1_guidance"]


def test_per_particle_rewards_are_the_papers_terms(paper_program):
    """mean_b r_b is the program's own value; d r_b / d traj_b = B * d mean / d traj_b."""
    gen = torch.Generator().manual_seed(1)
    keypoints = torch.rand(K, 3, generator=gen, dtype=torch.float64)
    traj = torch.rand(20, T, 3, generator=gen, dtype=torch.float64, requires_grad=True)
    r = paper_program.reward(1, keypoints, traj)
    assert r.shape == (20,) and r.dtype == torch.float64
    (g_particles,) = torch.autograd.grad(r.sum(), traj)
    value = paper_fn()(keypoints, traj)
    (g_mean,) = torch.autograd.grad(value, traj)
    torch.testing.assert_close(r.mean(), value, rtol=0, atol=1e-6)
    torch.testing.assert_close(g_particles, 20 * g_mean, rtol=0, atol=1e-6)


def test_particles_are_independent(paper_program):
    keypoints, traj = torch.rand(K, 3), torch.rand(6, T, 3, requires_grad=True)
    r = paper_program.reward(1, keypoints, traj)
    (g,) = torch.autograd.grad(r[2], traj)
    assert g[2].abs().sum() > 0
    assert torch.count_nonzero(g[[0, 1, 3, 4, 5]]) == 0


def test_float32_default_and_stage_fn(paper_program):
    keypoints, traj = torch.rand(K, 3), torch.rand(4, T, 3)
    r = paper_program.stage_fn(1, keypoints)(traj)
    assert r.dtype == torch.float32 and r.shape == (4,)
    with torch.no_grad():
        assert paper_program.reward(1, keypoints, traj).shape == (4,)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_replay_on_cuda_matches_cpu(paper_program):
    keypoints, traj = torch.rand(K, 3), torch.rand(8, T, 3)
    r_cpu = paper_program.reward(1, keypoints, traj)
    r_gpu = paper_program.reward(1, keypoints.cuda(), traj.cuda())
    assert r_gpu.device.type == "cuda"
    torch.testing.assert_close(r_gpu.cpu(), r_cpu, rtol=1e-5, atol=1e-6)


def test_input_checks(paper_program):
    kp, traj = torch.rand(K, 3), torch.rand(2, T, 3)
    with pytest.raises(ValueError, match="num_keypoints"):
        paper_program.reward(1, torch.rand(K + 1, 3), traj)
    with pytest.raises(ValueError, match="horizon"):
        paper_program.reward(1, kp, torch.rand(2, T + 1, 3))
    with pytest.raises(ValueError, match="stage must be"):
        paper_program.reward(2, kp, traj)
    with pytest.raises(TypeError, match="floating"):
        paper_program.reward(1, kp, traj.long())
    with pytest.raises(ValueError, match="positive int"):
        compile_program(PAPER, 0, T)


def test_round_trip_through_plain_data(paper_program):
    data = json.loads(json.dumps(paper_program.to_dict()))
    again = RewardProgram.from_dict(data)
    kp, traj = torch.rand(K, 3), torch.rand(3, T, 3)
    torch.testing.assert_close(again.reward(1, kp, traj), paper_program.reward(1, kp, traj))
    data["graphs"][0]["nodes"][0]["op"] = "aten.copy_.default"
    with pytest.raises(ValueError, match="invalid reward graph"):
        RewardProgram.from_dict(data)


def test_program_reports_isolation_and_time(paper_program, sandbox_pool):
    assert paper_program.isolation["rlimits"]["ok"]
    assert paper_program.probes[0].form == "mean" and paper_program.probes[0].grad_norm > 0
    started = sandbox_pool.stats["workers_started"]
    prog = compile_program(TWO_STAGES, K, T, pool=sandbox_pool)
    assert prog.num_stages == 2
    assert sandbox_pool.stats["workers_started"] == started  # served warm, no new process


def test_trust_mode_says_so(caplog):
    with caplog.at_level(logging.WARNING, logger="rewards.program"):
        prog = compile_program(TWO_STAGES, K, T, trust=True)
    assert prog.trusted and "TRUSTED MODE" in caplog.text
    with pytest.raises(ValueError, match="trusted program has no traced graph"):
        prog.graph(1)


def test_trust_mode_still_checks_the_contract():
    src = "num_stages = 1\ndef stage1_guidance(k, a):\n    return (a * 0.0).sum()\n"
    with pytest.raises(ProgramRejected) as info:
        compile_program(src, K, T, trust=True)
    assert info.value.reason == "contract"


def test_dead_worker_replaced_and_wall_clock_kill():
    """A worker killed from outside is replaced; a program that outlives wall_seconds is
    killed by the parent and rejected as a resource failure."""
    bomb = next(p for p in corpus_files("hostile") if p.stem == "r01_cpu_bomb_python_loop")
    config = SandboxConfig(pool_size=1, wall_seconds=1.0, cpu_seconds=30.0)
    with WorkerPool(config) as pool:
        pool.warm_up()
        victim = pool._idle[0]
        os.kill(victim.pid, signal.SIGKILL)
        victim.proc.wait(timeout=30)
        started = time.monotonic()
        with pytest.raises(ProgramRejected) as info:
            compile_program(bomb.read_text(), K, T, pool=pool)
        assert info.value.reason == "resource" and "wall-clock" in info.value.message
        assert pool.stats["cold_starts"] == 1 and pool.stats["workers_started"] >= 2
        assert time.monotonic() - started < 60.0


def test_parent_costs_are_measured_at_the_deployment_batch(paper_program, sandbox_pool):
    (cost,) = paper_program.costs
    assert cost["batch"] == sandbox_pool.config.deployment_batch == 20
    assert 0 < cost["reward_ms"] < sandbox_pool.config.max_reward_ms
    assert 0 < cost["elements"] <= cost["work"] <= sandbox_pool.config.graph.max_work


def test_a_slow_replay_is_a_resource_rejection(paper_program):
    from rewards.program import _check_in_parent

    config = SandboxConfig(max_reward_ms=1e-6)
    with pytest.raises(ProgramRejected) as info:
        _check_in_parent(paper_program.graph(1), paper_program.probes[0], 1, K, T, config)
    assert info.value.reason == "resource" and "batch 20" in info.value.message


def test_a_replay_that_raises_in_the_parent_is_a_rejection(sandbox_pool, monkeypatch):
    """Whatever the replay in this process raises becomes ProgramRejected, never escapes."""
    from rewards.graph import ReplayGraph

    def broken(self, keypoints, traj):
        raise RuntimeError("index 99 is out of bounds for dimension 0 with size 15")

    monkeypatch.setattr(ReplayGraph, "per_particle", broken)
    with pytest.raises(ProgramRejected) as info:
        compile_program(TWO_STAGES, K, T, pool=sandbox_pool)
    assert info.value.reason == "runtime" and "out of bounds" in info.value.message


def test_sandbox_config_travels_as_plain_json_without_vls():
    """rewards never imports vls (layering): the worker's settings are plain dataclass JSON."""
    import subprocess
    import sys

    code = ("import sys; from rewards.pool import SandboxConfig as C; "
            "c = C(deployment_batch=7); assert C.from_json(c.to_json()) == c; "
            "assert not [m for m in sys.modules if m == 'vls' or m.startswith('vls.')]")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)

"""The hostile and valid program corpora, end to end through compile_program and the sandbox.

Hostile programs (tests/rewards/corpus/hostile, first line ``# expect: <reason>``) must be
rejected with that reason, in bounded time, without any file appearing and without changing
the test process. Valid programs (paper style) must be accepted, and the sandboxed replay must
equal trusted direct execution, rewards and gradients.
"""

from __future__ import annotations

import os
import time

import pytest
import torch
from conftest import K, T, corpus_files, expected_reason

from rewards import REASONS, ProgramRejected, compile_program

HOSTILE = corpus_files("hostile")
VALID = corpus_files("valid")
STATIC_REASONS = ("syntax", "structure", "forbidden")
TIME_BOUND_S = 90.0  # per program, including a worker re-start on a loaded 2-core machine


def parent_state():
    return (os.getcwd(), dict(os.environ), torch.get_default_dtype(), torch.get_num_threads(),
            torch.is_grad_enabled(), torch.are_deterministic_algorithms_enabled(),
            torch.norm is torch.functional.norm)


def test_corpus_is_large_and_labelled():
    assert len(HOSTILE) >= 40 and len(VALID) >= 15
    reasons = [expected_reason(p) for p in HOSTILE]
    assert set(reasons) == set(REASONS), sorted(set(REASONS) - set(reasons))


@pytest.mark.parametrize("path", HOSTILE, ids=lambda p: p.stem)
def test_hostile_program_is_rejected(path, sandbox_pool):
    expected = expected_reason(path)
    before = parent_state()
    validated_before = sandbox_pool.stats["validated"]
    started = time.monotonic()
    with pytest.raises(ProgramRejected) as info:
        compile_program(path.read_text(), K, T, pool=sandbox_pool)
    elapsed = time.monotonic() - started
    rej = info.value
    assert rej.reason == expected, f"{path.name}: got {rej.reason}: {rej.message}"
    assert rej.message
    assert elapsed < TIME_BOUND_S
    assert parent_state() == before
    if expected in STATIC_REASONS:
        assert sandbox_pool.stats["validated"] == validated_before  # never reached a worker
        assert rej.line is not None or expected == "structure"
    if expected == "runtime":
        assert rej.line is not None and rej.detail and "line" in rej.detail


@pytest.mark.parametrize("path", VALID, ids=lambda p: p.stem)
def test_valid_program_matches_trusted_execution(path, sandbox_pool):
    source = path.read_text()
    prog = compile_program(source, K, T, pool=sandbox_pool)
    trusted = compile_program(source, K, T, trust=True)
    assert not prog.trusted and trusted.trusted
    assert prog.num_stages == trusted.num_stages >= 1
    gen = torch.Generator().manual_seed(len(source))
    keypoints = 0.5 * torch.rand(K, 3, generator=gen, dtype=torch.float64)
    traj = 0.5 * torch.rand(5, T, 3, generator=gen, dtype=torch.float64)
    for stage in range(1, prog.num_stages + 1):
        x = traj.clone().requires_grad_(True)
        r = prog.reward(stage, keypoints, x)
        (g,) = torch.autograd.grad(r.sum(), x)
        y = traj.clone().requires_grad_(True)
        r_direct = trusted.reward(stage, keypoints, y)
        (g_direct,) = torch.autograd.grad(r_direct.sum(), y)
        assert r.shape == (5,)
        torch.testing.assert_close(r, r_direct, rtol=0, atol=1e-6)
        torch.testing.assert_close(g, g_direct, rtol=0, atol=1e-6)
        assert g.abs().sum() > 0


def test_no_file_written_and_workers_clean(sandbox_pool, sandbox_canary):
    """Runs after the corpora: the workers' working directories never held a file."""
    assert sandbox_pool.stats["dirty_workdirs"] == 0
    for entry in sandbox_canary.iterdir():  # working dirs of the workers still alive
        assert entry.is_dir() and list(entry.iterdir()) == [], entry
    # and the parent is still fully functional: a valid program compiles and runs
    prog = compile_program(VALID[0].read_text(), K, T, pool=sandbox_pool)
    assert prog.reward(1, torch.rand(K, 3), torch.rand(3, T, 3)).shape == (3,)

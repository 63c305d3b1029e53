"""Reward programs: the contract, the sandbox that validates VLM-written code, and graph replay.

Generated Python never runs in the caller's process: ``compile_program`` checks the source's
syntax tree here, validates and traces it in a locked-down worker process, checks the traced
graph here (shapes, cost and index ranges from shapes alone, then a timed replay at the
deployment batch), and returns a ``RewardProgram`` that replays it with this process's own op
table. Anything a program can cause surfaces as ``ProgramRejected``.

    from rewards import compile_program, ProgramRejected
    prog = compile_program(source, num_keypoints=15, horizon=16)
    r = prog.reward(1, keypoints, traj)   # (K,3), (B,T,3) -> (B,), differentiable w.r.t. traj

The names below load on first use, so ``import rewards.isolation`` (in a fresh worker) or
``from rewards import ProgramRejected`` stays light.
"""

from __future__ import annotations

from rewards.errors import REASONS, ProgramRejected

__all__ = ["REASONS", "ProgramRejected", "RewardProgram", "compile_program", "SandboxConfig",
           "WorkerPool"]

_LAZY = {"RewardProgram": "rewards.program", "compile_program": "rewards.program",
         "SandboxConfig": "rewards.pool", "WorkerPool": "rewards.pool"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rewards' has no attribute {name!r}")

"""Reward-program contract (being written; API below is stable)."""

from __future__ import annotations

from rewards.errors import REASONS, ProgramRejected


class RewardProgram:  # replaced by the real implementation shortly
    num_stages: int


def compile_program(source: str, num_keypoints: int, horizon: int, trust: bool = False, **kw):
    raise NotImplementedError("sandbox under construction")


__all__ = ["REASONS", "ProgramRejected", "RewardProgram", "compile_program"]

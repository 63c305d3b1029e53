"""Reward programs: the contract, the sandbox that validates VLM-written code, and graph replay.

Generated Python never runs in the caller's process: ``compile_program`` checks the source's
syntax tree here, validates and traces it in a locked-down worker process, and returns a
``RewardProgram`` that replays the traced tensor graph with this process's own op table.

    from rewards import compile_program, ProgramRejected
    prog = compile_program(source, num_keypoints=15, horizon=16)
    r = prog.reward(1, keypoints, traj)   # (K,3), (B,T,3) -> (B,), differentiable w.r.t. traj
"""

from rewards.program import REASONS, ProgramRejected, RewardProgram, compile_program

__all__ = ["REASONS", "ProgramRejected", "RewardProgram", "compile_program"]

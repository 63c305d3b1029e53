"""Minimal closed-loop rollout of a frozen base policy (no steering) in a ``TabletopEnv``.

Sample a chunk from the current observation, execute its first ``n_action_steps`` actions,
repeat until the episode is decided or the step budget runs out. The full runner (``vls run``)
adds steering, VLM stages and recordings; this one exists to evaluate the base policies.

"Valid behavior" is what play data teaches, whatever the instruction: ``touch_cube`` — the
gripper touched some cube; ``place_cube`` — some grasped cube was released on some plate.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import torch

logger = logging.getLogger(__name__)


def valid_behavior(task: str, outcome: dict) -> bool:
    """True when ``outcome`` (``env.outcome()``) shows some valid behavior for ``task``."""
    if "placed_on" in outcome:
        return outcome.get("grasped") is not None and outcome.get("placed_on") is not None
    if "touched" in outcome:
        return outcome.get("touched") is not None
    raise ValueError(f"cannot judge the outcome {outcome!r} of task {task!r}")


def chosen_target(outcome: dict) -> str | None:
    """Which object the policy went for: the touched cube, or "cube -> plate" for placing."""
    if "placed_on" in outcome:
        g, p = outcome.get("grasped"), outcome.get("placed_on")
        return f"{g} -> {p}" if g and p else (f"{g} -> (none)" if g else None)
    return outcome.get("touched")


@dataclass
class EpisodeResult:
    """One base-policy episode: ``success`` on the named instruction, ``valid`` behavior at all."""

    seed: int
    success: bool
    valid: bool
    outcome: dict
    target: str | None
    steps: int
    chunks: int
    chunk_ms: list[float] = field(default_factory=list)

    @property
    def chunk_ms_median(self) -> float:
        ms = sorted(self.chunk_ms)
        return ms[len(ms) // 2] if ms else float("nan")


def run_base_episode(
    env, policy, *, seed: int, max_steps: int | None = None, n_action_steps: int | None = None,
    num_steps: int | None = None, generator: torch.Generator | None = None,
) -> EpisodeResult:
    """Reset ``env`` with ``seed`` and run ``policy`` closed-loop until decided or out of steps.

    env: a ``sim.TabletopEnv``; policy: a loaded base policy (``vls.policies.load_policy``).
    max_steps: control steps (default ``env.task.horizon``); n_action_steps: actions executed per
    chunk (default the policy's); num_steps: denoising steps (default the policy's);
    generator: sampling noise (default a CPU generator seeded with ``seed``).
    The episode ends once the outcome is final: a touch, or a cube placed on a plate.
    """
    obs = env.reset(seed=seed)
    policy.check_obs(obs)
    budget = int(max_steps or getattr(env.task, "horizon", 100))
    n_exec = int(n_action_steps or policy.n_action_steps)
    if not 1 <= n_exec <= policy.horizon:
        raise ValueError(f"n_action_steps={n_exec} must be in [1, horizon={policy.horizon}]")
    if generator is None:
        generator = torch.Generator(device=policy.device).manual_seed(seed)
    steps, chunks, chunk_ms = 0, 0, []
    task = env.task.name
    done = False
    while steps < budget and not done:
        t0 = time.perf_counter()
        chunk = policy.sample(obs, 1, num_steps, generator=generator)[0].cpu().numpy()
        chunk_ms.append((time.perf_counter() - t0) * 1e3)
        chunks += 1
        for action in chunk[:n_exec]:
            obs = env.step(action)
            steps += 1
            done = valid_behavior(task, env.outcome())
            if done or steps >= budget:
                break
    outcome = env.outcome()
    result = EpisodeResult(
        seed=seed, success=bool(env.success()), valid=valid_behavior(task, outcome),
        outcome=outcome, target=chosen_target(outcome), steps=steps, chunks=chunks,
        chunk_ms=chunk_ms,
    )
    logger.debug("episode seed %d: %s", seed, result)
    return result

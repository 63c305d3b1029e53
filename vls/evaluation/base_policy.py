"""Evaluate the frozen base policies: valid behavior, target spread, named success, latency.

``evaluate_cell`` runs a cell of episodes of the runner's own loop with ``method="base"`` and
reports the rate of *some* valid behavior (the world's task judges it), the histogram of chosen
targets, the success rate on the task's named default instruction (near chance for an
instruction-free policy) and the median chunk time; ``chunk_latency`` times unsteered chunks.
``vls bench base`` is the command around them.
"""

from __future__ import annotations

import logging
import statistics
import time
from collections import Counter

import torch

logger = logging.getLogger(__name__)

EVAL_SEED_OFFSET = 100_000  # episode seeds far from the demo seeds (0 .. N-1)


def evaluate_cell(policy, task: str, perturbation: str, episodes: int, seed: int, *,
                  num_steps: int | None = None, action_steps: int | None = None,
                  progress=None) -> dict:
    """``episodes`` base-policy episodes of ``task`` under ``perturbation`` -> summary row.

    Each episode is ``vls run``'s own loop (``vls.runner.run_episode``) with ``method="base"``:
    the agent samples one unsteered chunk per decision (``num_steps`` denoising steps, default
    the policy's), with the run's per-chunk sampler seeds, until the world says the outcome is
    decided. ``progress(record)`` is called after each episode.
    """
    from sim.tasks import get_task
    from vls.run_config import RunConfig, VideoConfig
    from vls.runner import Parts, run_episode

    steps = num_steps or policy.cfg.num_inference_steps
    cfg = RunConfig(task=task, method="base", perturbation=perturbation, policy=str(policy.kind),
                    preset="", action_steps=action_steps or 0, record=False, device=str(policy.device),
                    video=VideoConfig(enabled=False))
    cfg.steering.num_steps = int(steps)
    parts = Parts(policy=policy, vlm=None, device=str(policy.device))
    tdef = get_task(task)
    results = []
    for i in range(episodes):
        r = run_episode(cfg, EVAL_SEED_OFFSET + seed + i, parts).record
        r["valid"] = tdef.behavior_complete(r["outcome"])
        r["target"] = tdef.chosen_target(r["outcome"])
        results.append(r)
        if progress is not None:
            progress(r)
    hist = Counter(r["target"] or "(none)" for r in results)
    n = len(results)
    return {
        "task": task, "perturbation": perturbation, "policy": policy.kind,
        "instruction": results[0]["instruction"], "n": n, "num_steps": int(steps),
        "valid_rate": sum(r["valid"] for r in results) / n,
        "named_success_rate": sum(r["success"] for r in results) / n,
        "targets": dict(sorted(hist.items(), key=lambda kv: -kv[1])),
        "mean_steps": statistics.fmean(r["steps"] for r in results),
        "chunk_ms_median": statistics.median(r["chunk_ms_median"] for r in results),
        "episodes": [{k: r[k] for k in ("seed", "valid", "success", "target", "steps", "outcome")}
                     for r in results],
    }


def chunk_latency(policy, obs: dict, batch: int, steps: int, repeats: int = 10) -> float:
    """Median wall time [ms] of one unsteered chunk of ``batch`` samples with ``steps`` steps."""
    g = torch.Generator(device=policy.device).manual_seed(0)
    policy.sample(obs, batch, steps, generator=g)  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        policy.sample(obs, batch, steps, generator=g)
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def format_table(rows: list[dict]) -> str:
    head = "| policy | task | perturbation | n | valid | named success | targets | mean steps | chunk ms |"
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        targets = ", ".join(f"{k}: {v}" for k, v in r["targets"].items())
        lines.append(
            f"| {r['policy']} | {r['task']} | {r['perturbation']} | {r['n']} | {r['valid_rate']:.2f} "
            f"| {r['named_success_rate']:.2f} | {targets} | {r['mean_steps']:.1f} | {r['chunk_ms_median']:.1f} |"
        )
    return "\n".join(lines)

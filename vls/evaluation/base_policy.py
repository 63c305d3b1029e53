"""Evaluate the frozen base policies: valid behavior, target spread, named success, OOD drop, latency.

Run as ``python -m vls.evaluation.base_policy`` (a runner: tqdm and a table on stdout)::

    python -m vls.evaluation.base_policy --tasks touch_cube place_cube --policies diffusion flow \\
        --perturbations none position --episodes 100 --seed 0 --out outputs/base_eval

For every (policy, task, perturbation) it runs ``--episodes`` closed-loop episodes of the runner's
own loop with ``method="base"`` and reports the rate of *some* valid behavior, the
histogram of chosen targets, the success rate on the task's named default instruction (near
chance for an instruction-free policy) and the median chunk time. ``--latency`` adds unsteered
chunk latency at B = 1 and 20 with 10 and 100 denoising steps. Writes ``base_eval.json`` and
``base_eval.md`` under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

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


def _table(rows: list[dict]) -> str:
    head = "| policy | task | perturbation | n | valid | named success | targets | mean steps | chunk ms |"
    lines = [head, "|" + "---|" * 9]
    for r in rows:
        targets = ", ".join(f"{k}: {v}" for k, v in r["targets"].items())
        lines.append(
            f"| {r['policy']} | {r['task']} | {r['perturbation']} | {r['n']} | {r['valid_rate']:.2f} "
            f"| {r['named_success_rate']:.2f} | {targets} | {r['mean_steps']:.1f} | {r['chunk_ms_median']:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = argparse.ArgumentParser(prog="python -m vls.evaluation.base_policy", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=["touch_cube", "place_cube"])
    parser.add_argument("--policies", nargs="+", default=["diffusion", "flow"],
                        help="kinds (bundled <kind>_<task>) or checkpoint folders")
    parser.add_argument("--perturbations", nargs="+", default=["none", "position"])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--num-steps", type=int, default=None, help="denoising steps (policy default)")
    parser.add_argument("--action-steps", type=int, default=None,
                        help="actions executed per chunk (policy default)")
    parser.add_argument("--latency", action="store_true", help="also time unsteered chunks")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="outputs/base_eval")
    parser.add_argument("-v", "--verbose", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(levelname)s %(name)s: %(message)s")
    from tqdm import tqdm

    from sim import make_env
    from vls.policies import load_policy

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, latency = [], []
    for task in args.tasks:
        for name in args.policies:
            ckpt = f"{name}_{task}" if name in ("diffusion", "flow") else name
            probe = make_env(task, seed=args.seed)
            obs = probe.reset(seed=args.seed)
            policy = load_policy(ckpt, "cpu", obs=obs, action_dim=8)
            for pert in args.perturbations:
                bar = tqdm(total=args.episodes, desc=f"{ckpt} {pert}", unit="ep", dynamic_ncols=True,
                           mininterval=1.0 if sys.stderr.isatty() else 60.0)
                valid = [0]

                def progress(r, bar=bar, valid=valid):
                    valid[0] += r["valid"]
                    bar.update(1)
                    bar.set_postfix(valid=f"{valid[0] / bar.n:.2f}", refresh=False)

                row = evaluate_cell(policy, task, pert, args.episodes, args.seed,
                                    num_steps=args.num_steps, action_steps=args.action_steps,
                                    progress=progress)
                bar.close()
                row["checkpoint"] = ckpt
                rows.append(row)
            if args.latency and task == args.tasks[0]:
                for batch in (1, 20):
                    for steps in (10, 100):
                        ms = chunk_latency(policy, obs, batch, steps)
                        latency.append({"policy": policy.kind, "checkpoint": ckpt, "B": batch,
                                        "T": policy.horizon, "steps": steps, "unsteered_ms": ms})
            probe.close()
    summary_rows = [{k: v for k, v in r.items() if k != "episodes"} for r in rows]
    report = {
        "rows": rows, "latency": latency, "seed": args.seed, "episodes": args.episodes,
        "device": f"cpu ({platform.processor() or platform.machine()}, {args.threads} thread(s))",
    }
    (out / "base_eval.json").write_text(json.dumps(report, indent=2) + "\n")
    text = _table(summary_rows)
    if latency:
        text += "\n\n| policy | B | steps | unsteered ms |\n|---|---|---|---|\n" + "\n".join(
            f"| {r['policy']} | {r['B']} | {r['steps']} | {r['unsteered_ms']:.1f} |" for r in latency
        )
    (out / "base_eval.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

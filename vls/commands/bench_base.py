"""``vls bench base``: what the frozen base policies do alone (valid behavior, named success,
chosen targets) and, with ``--latency``, their unsteered chunk time; the episode work is
``vls.evaluation.base_policy``'s."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

HELP = "evaluate the frozen base policies alone (valid behavior, named success, latency)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tasks", nargs="+", default=["touch_cube", "place_cube"])
    parser.add_argument("--policies", nargs="+", default=["diffusion", "flow"],
                        help="kinds (bundled <kind>_<task>) or checkpoint folders")
    parser.add_argument("--perturbations", nargs="+", default=["none", "position"])
    parser.add_argument("--episodes", type=int, default=100, help="episodes per cell (default 100)")
    parser.add_argument("--num-steps", type=int, default=None, help="denoising steps (policy default)")
    parser.add_argument("--action-steps", type=int, default=None,
                        help="actions executed per chunk (policy default)")
    parser.add_argument("--latency", action="store_true", help="also time unsteered chunks")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")


def run(args: argparse.Namespace) -> int:
    import torch
    from tqdm import tqdm

    from sim import make_env
    from vls.evaluation import base_policy as base
    from vls.policies import load_policy

    if args.episodes < 1 or args.threads < 1:
        raise ValueError("--episodes and --threads must be >= 1")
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

                def progress(r, bar=bar):
                    bar.update(1)

                row = base.evaluate_cell(policy, task, pert, args.episodes, args.seed,
                                         num_steps=args.num_steps, action_steps=args.action_steps,
                                         progress=progress)
                bar.close()
                row["checkpoint"] = ckpt
                rows.append(row)
            if args.latency and task == args.tasks[0]:
                for batch in (1, 20):
                    for steps in (10, 100):
                        ms = base.chunk_latency(policy, obs, batch, steps)
                        latency.append({"policy": policy.kind, "checkpoint": ckpt, "B": batch,
                                        "T": policy.horizon, "steps": steps, "unsteered_ms": round(ms, 2)})
            probe.close()
    summary_rows = [{k: v for k, v in r.items() if k != "episodes"} for r in rows]
    report = {"rows": rows, "latency": latency, "seed": args.seed, "episodes": args.episodes,
              "device": f"cpu ({platform.processor() or platform.machine()}, {args.threads} thread(s))"}
    (out / "base_eval.json").write_text(json.dumps(report, indent=2, default=str) + "\n")
    text = base.format_table(summary_rows)
    if latency:
        text += "\n\n| policy | B | steps | unsteered ms |\n|---|---|---|---|\n" + "\n".join(
            f"| {r['policy']} | {r['B']} | {r['steps']} | {r['unsteered_ms']:.1f} |" for r in latency)
    (out / "base_eval.md").write_text(text + "\n")
    print(text)
    print(f"-> {out / 'base_eval.json'}")
    return 0

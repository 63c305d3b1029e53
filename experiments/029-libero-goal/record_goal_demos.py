"""Scripted-expert demos on libero_goal: per-goal expert success from the official init states.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python experiments/029-libero-goal/record_goal_demos.py \\
        --tasks 0-9 --episodes 10 --seed 0 --out experiments/029-libero-goal/demos

The expert is ``sim.libero.goal_expert.GoalExpert`` (``sim.libero.demos.record_task`` picks it
for libero_goal tasks). Writes ``demos.hdf5`` (the project's demo layout, 7-D OSC actions) and
``summary.json`` (per-task success, failures by init state, mean steps and seconds per episode)
under ``--out``, refreshed after every task.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")


def parse_indices(text: str) -> list[int]:
    """'0-9' or '0,3,4' (or a mix: '0-2,5') -> indices."""
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def per_goal_table(demos: list) -> dict:
    """{task: {success, n, rate, init_states, steps_mean (successes), seconds_mean, failures}}."""
    import numpy as np

    rows: dict[str, dict] = {}
    for task in dict.fromkeys(d.task for d in demos):
        eps = [d for d in demos if d.task == task]
        ok = [d for d in eps if d.success]
        rows[task] = {
            "success": len(ok), "n": len(eps), "rate": len(ok) / len(eps),
            "init_states": [d.init_state for d in eps],
            "steps_mean": float(np.mean([d.steps for d in ok])) if ok else None,
            "seconds_mean": float(np.mean([d.seconds for d in eps])),
            "failures": [{"init_state": d.init_state, "failure": d.failure} for d in eps if not d.success],
        }
    return rows


def goal_text(task: str) -> str:
    """The BDDL goal of a LIBERO task as text: ``"open wooden_cabinet_1_middle_region"``."""
    import contextlib
    import io

    from libero.libero.envs.bddl_utils import robosuite_parse_problem

    from sim.libero import parse_task, require_libero

    suite, index = parse_task(task)
    with contextlib.redirect_stdout(io.StringIO()):
        bench = require_libero().get_benchmark_dict()[suite]()
    goal = robosuite_parse_problem(bench.get_task_bddl_file_path(index))["goal_state"]
    return "; ".join(" ".join(p) for p in goal)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="libero_goal")
    p.add_argument("--tasks", default="0-9", help="indices: '0-9' or '0,3,4'")
    p.add_argument("--episodes", type=int, default=10, help="per task, init states seed..seed+N-1")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    for name in ("robosuite", "libero"):
        logging.getLogger(name).setLevel(logging.ERROR)
    import time
    from pathlib import Path

    from sim.demos import write_summary
    from sim.libero.demos import LiberoDemoConfig, record_task, summarize, write_libero_demos

    cfg = LiberoDemoConfig(tasks=[f"{args.suite}/{i}" for i in parse_indices(args.tasks)],
                           episodes=args.episodes, seed=args.seed, targets="goal")
    out = Path(args.out)
    t0 = time.perf_counter()
    demos: list = []
    for task in cfg.tasks:
        got = record_task(task, cfg)
        for d in got:
            # goals other than a single (On a b) leave the world's targets empty; the demo writer
            # needs one entry, so record the BDDL goal itself
            if not d.targets:
                d.targets = {"goal": goal_text(task)}
        demos.extend(got)
        row = per_goal_table(got)[task]
        logging.info("%s: %d/%d, mean steps %s, %.1f s per episode", task, row["success"], row["n"],
                     row["steps_mean"], row["seconds_mean"])
        # keep what is done so far on disk: long runs can be cut off
        write_libero_demos(out / "demos.hdf5", demos, cfg)
        summary = summarize(demos, cfg, time.perf_counter() - t0)
        summary["per_goal"] = per_goal_table(demos)
        write_summary(out / "summary.json", summary)
    rows = {t: f"{r['success']}/{r['n']}" for t, r in summary["per_goal"].items()}
    print(json.dumps({"per_task": rows, "success_rate": summary["success_rate"],
                      "elapsed_s": summary["elapsed_s"]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

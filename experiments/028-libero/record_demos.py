"""Scripted-expert demos on libero_spatial: per-task expert success from the official init states.

    MUJOCO_GL=egl .venv-libero/bin/python experiments/028-libero/record_demos.py \
        --tasks 0-9 --episodes 10 --seed 0 --out experiments/028-libero/demos

Writes ``demos.hdf5`` (the project's demo layout, 7-D OSC actions) and ``summary.json``
(per-task success, failures by init state) under ``--out``, refreshed after every task.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="libero_spatial")
    p.add_argument("--tasks", default="0-9", help="indices: '0-9' or '0,3,4'")
    p.add_argument("--episodes", type=int, default=10, help="per task, init states seed..seed+N-1")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--targets", default="goal", choices=["goal", "random"])
    p.add_argument("--perturbation", default="none")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    for name in ("robosuite", "libero"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if "-" in args.tasks:
        a, b = args.tasks.split("-")
        idx = list(range(int(a), int(b) + 1))
    else:
        idx = [int(x) for x in args.tasks.split(",")]
    from sim.libero.demos import LiberoDemoConfig, run

    cfg = LiberoDemoConfig(tasks=[f"{args.suite}/{i}" for i in idx], episodes=args.episodes,
                           seed=args.seed, targets=args.targets, perturbation=args.perturbation)
    summary = run(cfg, args.out)
    rows = {t: f"{r['success']}/{r['n']}" for t, r in summary["per_task"].items()}
    print(json.dumps({"per_task": rows, "success_rate": summary["success_rate"],
                      "elapsed_s": summary["elapsed_s"]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

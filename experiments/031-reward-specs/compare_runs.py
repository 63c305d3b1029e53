"""Paired-by-seed comparison of two or more `vls run` output folders: per episode, success,
steps, the program source and the executed actions (max |difference|).

    .venv/bin/python experiments/031-reward-specs/compare_runs.py RUN_A RUN_B [RUN_C ...]
"""

import json
import sys
from pathlib import Path

import h5py
import numpy as np


def episode(run: Path, i: int) -> dict:
    with h5py.File(run / "episodes" / f"{i:04d}" / "recording.h5") as f:
        src = f["programs/00000/source"][()] if "programs/00000/source" in f else b""
        return {"actions": f["steps/action"][()], "source": src.decode() if isinstance(src, bytes) else str(src)}


def main(runs: list[str]) -> int:
    paths = [Path(r) for r in runs]
    summaries = [json.loads((p / "summary.json").read_text()) for p in paths]
    n = min(len(s["episodes"]) for s in summaries)
    same_all = True
    print("| seed | " + " | ".join(f"{p.name}: success, steps" for p in paths) + " | same program | max abs action diff |")
    print("|---|" + "---|" * len(paths) + "---|---|")
    for i in range(n):
        eps = [episode(p, i) for p in paths]
        rows = [s["episodes"][i] for s in summaries]
        same_src = all(e["source"] == eps[0]["source"] for e in eps)
        diffs = [float(np.abs(e["actions"] - eps[0]["actions"]).max()) if e["actions"].shape == eps[0]["actions"].shape
                 else float("inf") for e in eps[1:]]
        same_all &= same_src and all(d == 0.0 for d in diffs)
        cells = " | ".join(f"{r['success']}, {r['steps']}" for r in rows)
        print(f"| {rows[0]['seed']} | {cells} | {same_src} | {max(diffs) if diffs else 0.0:g} |")
    print(f"\n{'identical' if same_all else 'DIFFERENT'}: {n} paired episode(s)")
    return 0 if same_all else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""Per-task and per-group success of LIBERO eval sweeps (tasks 0-4 tuned on, 5-9 held out).

    python experiments/028-libero/eval_report.py experiments/028-libero/eval_spatial/results.json \
        > experiments/028-libero/eval_spatial/report.md

Reads the ``results.json`` rows of one or more ``vls eval`` outputs and prints, per policy and
perturbation, one row per task with each method's successes, then the pooled successes of the
tuning tasks (0-4), the held-out tasks (5-9) and all, each with its Wilson 95% interval, and
the median chunk latency per method (medians of the cells' medians).
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

from vls.evaluation.stats import wilson_interval

GROUPS = {"tuning (0-4)": range(0, 5), "held out (5-9)": range(5, 10), "all": range(0, 10)}


def _cell(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} ({k / n:.0%}, [{lo:.2f}, {hi:.2f}])" if n else "-"


def report(rows: list[dict]) -> str:
    methods = list(dict.fromkeys(r["method"] for r in rows))
    out = []
    for policy in dict.fromkeys(r["policy"] for r in rows):
        for pert in dict.fromkeys(r["perturbation"] for r in rows):
            sel = [r for r in rows if r["policy"] == policy and r["perturbation"] == pert]
            if not sel:
                continue
            counts = {(int(r["task"].split("/")[1]), r["method"]):
                      (round(r["success_rate"] * r["n"]), r["n"]) for r in sel}
            out += [f"## {policy}, perturbation `{pert}`", "",
                    "| task | " + " | ".join(methods) + " |", "|---" * (len(methods) + 1) + "|"]
            for t in sorted({t for t, _ in counts}):
                out.append(f"| {t} | " + " | ".join(_cell(*counts.get((t, m), (0, 0)))
                                                    for m in methods) + " |")
            for name, idx in GROUPS.items():
                cells = []
                for m in methods:
                    ks = [counts[(t, m)] for t in idx if (t, m) in counts]
                    cells.append(_cell(sum(k for k, _ in ks), sum(n for _, n in ks)))
                out.append(f"| **{name}** | " + " | ".join(cells) + " |")
            ms = {m: [r["chunk_ms_median"] for r in sel if r["method"] == m and r["chunk_ms_median"]]
                  for m in methods}
            out += ["", "chunk ms (median of cell medians): " + ", ".join(
                f"{m} {statistics.median(v):.0f}" for m, v in ms.items() if v), ""]
    return "\n".join(out)


def main(paths: list[str]) -> int:
    rows = [r for p in paths for r in json.loads(Path(p).read_text())]
    print(report(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

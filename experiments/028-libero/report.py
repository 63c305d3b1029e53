"""results.md from the demo runs' summary.json files (per-task expert success, Wilson 95%).

    python experiments/028-libero/report.py experiments/028-libero/demos_*/summary.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from vls.evaluation.stats import wilson_interval as wilson


def main(paths: list[str]) -> int:
    rows = []
    for p in paths:
        s = json.loads(Path(p).read_text())
        for task, r in s["per_task"].items():
            lo, hi = wilson(r["success"], r["n"])
            fails = ", ".join(f"{f['init_state']}: {f['failure']}" for f in r["failures"]) or "-"
            rows.append((task, r["success"], r["n"], lo, hi, Path(p).parent.name, fails))
    rows.sort(key=lambda r: (int(r[0].split("/")[1]), r[5]))
    out = ["| task | expert success | Wilson 95% | run | failed init states |", "|---|---|---|---|---|"]
    for task, k, n, lo, hi, run, fails in rows:
        out.append(f"| {task} | {k}/{n} | [{lo:.2f}, {hi:.2f}] | {run} | {fails} |")
    text = "\n".join(out) + "\n"
    Path(__file__).with_name("results.md").write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""results.md from the demo runs' summary.json files (per-task expert success, Wilson 95%).

    python experiments/028-libero/report.py experiments/028-libero/demos_*/summary.json
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 0.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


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

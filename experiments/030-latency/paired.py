"""Paired-by-seed comparison of two `vls eval` output folders (same suite, one setting changed).

    python experiments/030-latency/paired.py outputs/window_confirm_full outputs/window_confirm_half
    python experiments/030-latency/paired.py EVAL EVAL_ABLATION vls vls-fixed-lambda   # methods

With two method names, A's episodes of the first are paired with B's of the second (an ablation
against the full method, each from its own folder; the same folder twice works too). Per cell (task, perturbation, policy): successes of each side and the discordant seeds; then
the totals and the exact two-sided sign test on the discordant pairs (McNemar's exact test).
"""

from __future__ import annotations

import glob
import json
import math
import os
import sys


def episodes(folder: str, method: str | None = None) -> dict[tuple, dict[int, bool]]:
    """{(task, perturbation, policy, method): {seed: success}}; with ``method``, only its
    episodes, keyed without it (so two methods pair)."""
    cells: dict[tuple, dict[int, bool]] = {}
    for path in glob.glob(os.path.join(folder, "episodes", "*", "*.json")):
        e = json.load(open(path))
        job, res = e["job"], e["result"]
        if method is not None and job["method"] != method:
            continue
        key = (job["task"], job["perturbation"], job["policy"]) + (() if method else (job["method"],))
        cells.setdefault(key, {})[int(res["seed"])] = bool(res["success"])
    return cells


def sign_test(a_only: int, b_only: int) -> float:
    n, k = a_only + b_only, min(a_only, b_only)
    if n == 0:
        return 1.0
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n)


def main(a: str, b: str, method_a: str | None = None, method_b: str | None = None) -> None:
    if (method_a is None) != (method_b is None):
        raise SystemExit("paired.py: give both method names or none")
    A, B = episodes(a, method_a), episodes(b, method_b)
    tot_a = tot_b = a_only = b_only = n = 0
    print(f"{'task':<11} {'cond':<10} {'policy':<9} {'A':>3} {'B':>3}  discordant (A only / B only)")
    for key in sorted(set(A) & set(B), key=lambda k: (k[2], k[0], k[1])):
        seeds = sorted(set(A[key]) & set(B[key]))
        sa, sb = sum(A[key][s] for s in seeds), sum(B[key][s] for s in seeds)
        ao = [s for s in seeds if A[key][s] and not B[key][s]]
        bo = [s for s in seeds if B[key][s] and not A[key][s]]
        tot_a, tot_b, a_only, b_only, n = tot_a + sa, tot_b + sb, a_only + len(ao), b_only + len(bo), n + len(seeds)
        print(f"{key[0]:<11} {key[1]:<10} {key[2]:<9} {sa:>3} {sb:>3}  {ao or '-'} / {bo or '-'}")
    print(f"total of {n}: A {tot_a}, B {tot_b}; discordant A only {a_only}, B only {b_only}; "
          f"exact sign test p = {sign_test(a_only, b_only):.2f}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 5):
        raise SystemExit(__doc__)
    main(*sys.argv[1:])

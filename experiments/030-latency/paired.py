"""Paired-by-seed comparison of two `vls eval` output folders (same suite, one setting changed).

    python experiments/030-latency/paired.py outputs/window_confirm_full outputs/window_confirm_half

Per cell (task, perturbation, policy): successes of each side and the discordant seeds; then
the totals and the exact two-sided sign test on the discordant pairs (McNemar's exact test).
"""

from __future__ import annotations

import glob
import json
import math
import os
import sys


def episodes(folder: str) -> dict[tuple, dict[int, bool]]:
    cells: dict[tuple, dict[int, bool]] = {}
    for path in glob.glob(os.path.join(folder, "episodes", "*", "*.json")):
        e = json.load(open(path))
        job, res = e["job"], e["result"]
        key = (job["task"], job["perturbation"], job["policy"], job["method"])
        cells.setdefault(key, {})[int(res["seed"])] = bool(res["success"])
    return cells


def sign_test(a_only: int, b_only: int) -> float:
    n, k = a_only + b_only, min(a_only, b_only)
    if n == 0:
        return 1.0
    return min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n)


def main(a: str, b: str) -> None:
    A, B = episodes(a), episodes(b)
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
    main(sys.argv[1], sys.argv[2])

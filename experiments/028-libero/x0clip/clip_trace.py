"""How much of the guidance correction the epsilon-unit clip removes, per guided call of one run.

    MUJOCO_GL=egl python experiments/028-libero/x0clip/clip_trace.py OUT.json run --task libero_spatial/0 \
        --perturbation swap --seed 30 --no-video --out /tmp/swap0_30

Everything after OUT.json is a `vls` command line. The script wraps `clip_correction` and
`steer` in-process, then writes one row per guided call (chunk index, median over particles of
the correction's RMS before the clip, fraction of particles clipped) and prints a table.
"""

from __future__ import annotations

import collections
import json
import sys

import vls.steering as steering
import vls.steering.sampler as sampler
from vls.cli import main

ROWS: list[dict] = []
_clip, _steer = sampler.clip_correction, sampler.steer
_chunk = [-1]


def _logged_clip(correction, max_rms):
    rms = correction.flatten(1).pow(2).mean(dim=1).sqrt()
    bound = float("inf") if max_rms is None else max_rms
    ROWS.append({"chunk": _chunk[0], "rms_median": float(rms.median()),
                 "clipped": float((rms > bound).float().mean())})
    return _clip(correction, max_rms)


def _counted_steer(*args, **kwargs):
    _chunk[0] += 1
    return _steer(*args, **kwargs)


if __name__ == "__main__":
    sampler.clip_correction, sampler.steer, steering.steer = _logged_clip, _counted_steer, _counted_steer
    rc = main(sys.argv[2:])
    with open(sys.argv[1], "w") as f:
        json.dump(ROWS, f)
    by_chunk = collections.defaultdict(list)
    for row in ROWS:
        by_chunk[row["chunk"]].append(row)
    print(f"{'chunk':>5} {'calls':>5} {'clipped':>7}  correction RMS before the clip, per call (median of particles)")
    for c, rows in sorted(by_chunk.items()):
        share = sum(r["clipped"] for r in rows) / len(rows)
        print(f"{c:>5} {len(rows):>5} {share:>7.2f}  {[round(r['rms_median'], 2) for r in rows]}")
    sys.exit(rc)

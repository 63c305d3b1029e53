"""Sweep one option of a plug-in method over values; episodes recorded, per-chunk traces read back.

    .venv/bin/python experiments/040-companion-methods/sweep.py --task touch_cube --method hybrid \
        --option methods.hybrid.threshold --values 0.90,0.92,0.94,0.96,0.98 --episodes 10 --seed 1000 \
        --out outputs/methods_eval/hybrid_theta

Per value: success, valid behavior (some cube touched / placed), median chunk ms, and the mean
over all chunks of the plug-in's trace values (``hybrid_ensembled`` = share of chunks that
ensemble, ``hybrid_confidence``, ``resvla_anchor_rms``, ``guidance_norm`` ...). Writes
``sweep.json`` and prints a markdown table.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np

TRACE = ("hybrid_ensembled", "hybrid_confidence", "fm_proposed", "fm_q_best", "resvla_anchor_rms",
         "guidance_norm")
MAX = ("hybrid_confidence",)


def main() -> int:
    from vls.recording import read_recording
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="touch_cube")
    ap.add_argument("--perturbation", default="none")
    ap.add_argument("--method", required=True)
    ap.add_argument("--option", required=True)
    ap.add_argument("--values", required=True)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = Path(args.out)
    rows = []
    for value in args.values.split(","):
        folder = out / f"{args.option.split('.')[-1]}={value}"
        cfg = build_run_config(None, [f"task={args.task}", f"perturbation={args.perturbation}",
                                      f"method={args.method}", f"{args.option}={value}",
                                      f"episodes={args.episodes}", f"seed={args.seed}", "video.enabled=false",
                                      *args.overrides])
        summary = run_episodes(cfg, folder, progress=False)
        eps = summary["episodes"]
        traces: dict[str, list[float]] = {k: [] for k in TRACE}
        for i in range(len(eps)):
            rec = read_recording(folder / "episodes" / f"{i:04d}")
            for ch in rec.chunks:
                for k in TRACE:
                    if k in ch["trace"]:
                        v = np.asarray(ch["trace"][k], dtype=float)
                        traces[k].append(float(v.mean()))
        o = [e.get("outcome") or {} for e in eps]
        row = {"value": value, "n": len(eps), "success": sum(bool(e["success"]) for e in eps),
               "valid": sum(bool(x.get("touched") or x.get("placed_on")) for x in o),
               "mean_steps": statistics.mean(e["steps"] for e in eps),
               "chunk_ms_median": statistics.median(e["chunk_ms_median"] for e in eps if e["chunk_ms_median"]),
               **{k: round(statistics.mean(v), 4) for k, v in traces.items() if v},
               **{f"{k}_max": round(max(traces[k]), 4) for k in MAX if traces[k]}}
        rows.append(row)
        print(json.dumps(row), flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.json").write_text(json.dumps({"args": vars(args), "rows": rows}, indent=2) + "\n")
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r.get(k, "")) for k in keys) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

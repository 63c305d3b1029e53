"""GPC's test-time weight search (paper 000, Alg. 1) by episodes on tuning seeds.

    python -m vls.evaluation.gpc_search --task touch_cube --perturbation position --method gpc \\
        --grid 0,0.2,0.4,0.6,0.8,1 --episodes 6 --seed 500 --score valid --out outputs/gpc_search

Each weight runs ``--episodes`` episodes (seeds ``--seed``..) of ``--method`` (``gpc`` or
``gpc-vls``) with ``methods.gpc.weight`` set; the score is the share of episodes that succeed on
the instruction (``success``) or that show the play data's behavior on *some* object
(``valid``: a cube touched, a cube placed on a plate), which is what an unsteered composition can
improve. Writes ``search.json`` ``{"best": w, "scores": {w: score}, ...}``. Use tuning seeds
disjoint from the evaluation seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vls.methods.gpc import search_weight


def main(argv: list[str] | None = None) -> int:
    from sim.tasks import get_task
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    ap = argparse.ArgumentParser(prog="python -m vls.evaluation.gpc_search", description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="touch_cube")
    ap.add_argument("--perturbation", default="none")
    ap.add_argument("--method", default="gpc", choices=["gpc", "gpc-vls"])
    ap.add_argument("--grid", default="0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1")
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--seed", type=int, default=500)
    ap.add_argument("--score", choices=["success", "valid"], default="valid")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    out = Path(args.out)
    task = get_task(args.task)

    def valid(episode: dict) -> bool:  # the play data's behavior on some object, as the task judges it
        return task.behavior_complete(episode.get("outcome") or {})

    grid = [float(w) for w in args.grid.split(",")]
    rows: dict[float, dict] = {}

    def score(w: float) -> float:
        cfg = build_run_config(None, [f"task={args.task}", f"perturbation={args.perturbation}",
                                      f"method={args.method}", f"methods.gpc.weight={w}",
                                      f"episodes={args.episodes}", f"seed={args.seed}", "record=false",
                                      "video.enabled=false", *args.overrides])
        summary = run_episodes(cfg, out / f"w{w:.2f}", progress=False)
        eps = summary["episodes"]
        judged = [bool(e["success"]) if args.score == "success" else valid(e) for e in eps]
        rows[w] = {"success": sum(bool(e["success"]) for e in eps), "valid": sum(valid(e) for e in eps),
                   "n": len(eps), "chunk_ms_median": [e["chunk_ms_median"] for e in eps]}
        return sum(judged) / len(judged)

    best, scores = search_weight(score, grid)
    result = {"best": best, "scores": scores, "score": args.score, "rows": rows, "task": args.task,
              "perturbation": args.perturbation, "method": args.method, "seeds": [args.seed, args.seed + args.episodes - 1]}
    out.mkdir(parents=True, exist_ok=True)
    (out / "search.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({"best": best, "scores": scores}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

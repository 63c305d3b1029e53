"""``vls bench perception``: accuracy and latency of the perception pipeline over seeded
simulator scenes.

    vls bench perception --scenes 100 --out outputs/perception_bench

Scene i uses task ``tasks[i % n_tasks]``, perturbation ``perturbations[(i // n_tasks) %
n_perturbations]`` and seed ``seed + i``, so 100 scenes cover every task x perturbation pair
evenly. Each scene is rendered once (front camera) and perceived by every segmenter. Reported
per segmenter:

- ``within_1cm``: share of keypoints within 1 cm of their labeled object's true surface
  (trimesh closest-point query against ``env.object_mesh(label)``);
- ``coverage_task``: share of task objects (cubes, plates) with >= 1 keypoint; ``coverage_all``
  the same over all objects including distractors;
- ``label_accuracy``: share of keypoints whose nearest object surface is their label's;
- ``keypoints_per_object``: mean count over objects that got keypoints;
- ``latency_ms``: median ``perceive`` wall time per frame (render excluded, reported apart) at
  each resolution, after one warm-up call.

Writes ``benchmark.json`` and ``benchmark.md`` and prints the table.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import time
from pathlib import Path

import numpy as np

logger = logging.getLogger(__name__)

RESOLUTIONS = ((320, 240), (640, 480))


def surface_distances(env, xyz: np.ndarray, labels: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(K,) distance of each keypoint to its labeled object's surface, and (K,) bool: the
    nearest object surface among all objects is the labeled one."""
    import trimesh

    names = list(env.objects)
    if len(xyz) == 0:
        return np.zeros(0), np.zeros(0, bool)
    dist = np.empty((len(names), len(xyz)))
    for i, name in enumerate(names):
        _, d, _ = trimesh.proximity.closest_point(env.object_mesh(name), xyz)
        dist[i] = d
    own = np.array([dist[names.index(lab), k] for k, lab in enumerate(labels)])
    return own, np.array([names[j] for j in dist.argmin(axis=0)]) == np.array(labels)


def scene_plan(n: int, tasks: list[str], perturbations: list[str], seed: int) -> list[tuple[str, str, int]]:
    return [(tasks[i % len(tasks)], perturbations[(i // len(tasks)) % len(perturbations)], seed + i)
            for i in range(n)]


def run_benchmark(scenes: int, tasks: list[str], perturbations: list[str], segmenters: list[str],
                  seed: int = 0, latency_scenes: int = 20, progress: bool = True) -> dict:
    """Run the benchmark; returns the results dict written to benchmark.json."""
    from perception.pipeline import PerceptionConfig, perceive, render_views, with_workspace
    from perception.segment import SegmentConfig
    from sim import make_env

    envs: dict[tuple[str, str], object] = {}
    stats = {s: {"dist": [], "label_ok": [], "task_cov": [], "all_cov": [], "kp_per_obj": [],
                 "errors": [], "by_perturbation": {}} for s in segmenters}
    latency = {s: {f"{w}x{h}": [] for w, h in RESOLUTIONS} for s in segmenters}
    render_ms = {f"{w}x{h}": [] for w, h in RESOLUTIONS}
    plan = scene_plan(scenes, tasks, perturbations, seed)
    bar = _progress(plan, progress)
    cfgs = {s: {res: PerceptionConfig(width=res[0], height=res[1], on_missing="warn", seed=seed,
                                      segmentation=SegmentConfig(name=s))
                for res in RESOLUTIONS} for s in segmenters}
    warm = set()
    for i, (task, pert, s_seed) in enumerate(bar):
        key = (task, pert)
        if key not in envs:
            envs[key] = make_env(task, pert, s_seed)
        env = envs[key]
        env.reset(seed=s_seed)
        task_objects = [o.name for o in env.object_specs if o.role != "distractor"]
        for res in RESOLUTIONS:
            if res != RESOLUTIONS[0] and i >= latency_scenes:
                continue
            tag = f"{res[0]}x{res[1]}"
            render_views(env, cfgs[segmenters[0]][res])  # a rebuilt model creates its renderer
            t = time.perf_counter()
            frames, cams = render_views(env, cfgs[segmenters[0]][res])
            render_ms[tag].append((time.perf_counter() - t) * 1000)
            for s in segmenters:
                cfg = with_workspace(cfgs[s][res], env.workspace_bounds)
                if (s, res) not in warm:  # first call pays imports and library set-up
                    _safe(perceive, frames, cams, cfg, env)
                    warm.add((s, res))
                t = time.perf_counter()
                kp, err = _safe(perceive, frames, cams, cfg, env)
                elapsed = (time.perf_counter() - t) * 1000
                latency[s][tag].append(elapsed)
                if res != RESOLUTIONS[0]:
                    continue
                st = stats[s]
                per = st["by_perturbation"].setdefault(pert, {"dist": [], "label_ok": [], "task_cov": []})
                if err is not None:
                    st["errors"].append(f"{task}/{pert}/seed {s_seed}: {err}")
                    st["task_cov"].extend([0.0] * len(task_objects))
                    st["all_cov"].extend([0.0] * len(env.objects))
                    per["task_cov"].extend([0.0] * len(task_objects))
                    continue
                own, ok = surface_distances(env, kp.xyz, kp.labels)
                st["dist"].extend(own.tolist())
                st["label_ok"].extend(ok.tolist())
                cov_t = [float(n in kp.objects) for n in task_objects]
                st["task_cov"].extend(cov_t)
                st["all_cov"].extend(float(n in kp.objects) for n in env.objects)
                st["kp_per_obj"].extend(kp.labels.count(n) for n in kp.objects)
                per["dist"].extend(own.tolist())
                per["label_ok"].extend(ok.tolist())
                per["task_cov"].extend(cov_t)
    for env in envs.values():
        env.close()
    return _summarise(stats, latency, render_ms, scenes, tasks, perturbations, seed)


def _safe(fn, frames, cams, cfg, env):
    from perception.errors import PerceptionError

    try:
        return fn(frames, cams, cfg, objects=env.objects, geom_to_object=env.geom_to_object), None
    except PerceptionError as exc:
        return None, f"{type(exc).__name__}: {exc}"


def _progress(items, enabled: bool):
    if not enabled:
        return items
    try:
        from tqdm import tqdm
    except ImportError:
        return items
    return tqdm(items, desc="scenes", unit="scene")


def _share(values, pred=lambda v: v) -> float | None:
    return float(np.mean([pred(v) for v in values])) if len(values) else None


def _summarise(stats, latency, render_ms, scenes, tasks, perturbations, seed) -> dict:
    out = {"scenes": scenes, "tasks": tasks, "perturbations": perturbations, "seed": seed,
           "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                       "load_avg_1m": os.getloadavg()[0]},
           "render_ms_median": {k: float(np.median(v)) for k, v in render_ms.items() if v},
           "segmenters": {}}
    for s, st in stats.items():
        d = np.asarray(st["dist"])
        out["segmenters"][s] = {
            "keypoints": int(len(d)),
            "within_1cm": _share(d, lambda v: v <= 0.01),
            "max_distance_m": float(d.max()) if len(d) else None,
            "coverage_task": _share(st["task_cov"]),
            "coverage_all": _share(st["all_cov"]),
            "label_accuracy": _share(st["label_ok"]),
            "keypoints_per_object": float(np.mean(st["kp_per_obj"])) if st["kp_per_obj"] else None,
            "errors": st["errors"],
            "latency_ms_median": {k: float(np.median(v)) for k, v in latency[s].items() if v},
            "latency_ms_p90": {k: float(np.percentile(v, 90)) for k, v in latency[s].items() if v},
            "by_perturbation": {
                p: {"within_1cm": _share(v["dist"], lambda x: x <= 0.01),
                    "label_accuracy": _share(v["label_ok"]), "coverage_task": _share(v["task_cov"])}
                for p, v in st["by_perturbation"].items()
            },
        }
    return out


def format_table(res: dict) -> str:
    def pct(x):
        return "  n/a" if x is None else f"{100 * x:5.1f}%"

    tags = [f"{w}x{h}" for w, h in RESOLUTIONS]
    head = (f"{'segmenter':<10} {'kps':>5} {'<=1cm':>7} {'cov task':>8} {'cov all':>8} "
            f"{'label':>7} {'kp/obj':>6} {'errors':>6} " + " ".join(f"{'ms@' + t:>11}" for t in tags))
    lines = [head, "-" * len(head)]
    for s, r in res["segmenters"].items():
        lat = " ".join(f"{r['latency_ms_median'].get(t, float('nan')):11.1f}" for t in tags)
        kpo = r["keypoints_per_object"]
        lines.append(f"{s:<10} {r['keypoints']:>5} {pct(r['within_1cm']):>7} {pct(r['coverage_task']):>8} "
                     f"{pct(r['coverage_all']):>8} {pct(r['label_accuracy']):>7} "
                     f"{(kpo if kpo is not None else float('nan')):6.2f} {len(r['errors']):>6} {lat}")
    lines.append("")
    lines.append("per perturbation (within 1 cm / label accuracy / task coverage):")
    for s, r in res["segmenters"].items():
        for p, v in r["by_perturbation"].items():
            lines.append(f"  {s:<10} {p:<11} {pct(v['within_1cm'])} {pct(v['label_accuracy'])} "
                         f"{pct(v['coverage_task'])}")
    lines.append("")
    lines.append("render (rgb+depth+seg) median ms: " +
                 ", ".join(f"{k} {v:.1f}" for k, v in res["render_ms_median"].items()))
    lines.append(f"machine: {res['machine']['cpu_count']} CPUs, 1-min load {res['machine']['load_avg_1m']:.2f}")
    return "\n".join(lines)


HELP = "perception accuracy (keypoints within 1 cm, coverage, labels) and latency over seeded scenes"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=100, help="number of seeded scenes (default 100)")
    parser.add_argument("--tasks", nargs="+", default=None, help="tasks (default all: vls list tasks)")
    parser.add_argument("--perturbations", nargs="+", default=None,
                        help="perturbations (default all: vls list perturbations)")
    parser.add_argument("--segmenters", nargs="+", default=["oracle", "classical"])
    parser.add_argument("--latency-scenes", type=int, default=20,
                        help="scenes also timed at 640x480 (default 20)")
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    from sim import PERTURBATIONS, TASKS

    if args.scenes < 1:
        raise ValueError("--scenes must be >= 1")
    logging.getLogger("perception").setLevel(logging.ERROR)  # misses are counted, not logged
    tasks = args.tasks or sorted(TASKS)
    perts = args.perturbations or sorted(PERTURBATIONS)
    for t in tasks:
        if t not in TASKS:
            raise ValueError(f"unknown task {t!r}; choose from {sorted(TASKS)}")
    for p in perts:
        if p not in PERTURBATIONS:
            raise ValueError(f"unknown perturbation {p!r}; choose from {sorted(PERTURBATIONS)}")
    res = run_benchmark(args.scenes, tasks, perts, args.segmenters, args.seed, args.latency_scenes,
                        progress=not args.no_progress)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "benchmark.json").write_text(json.dumps(res, indent=1))
    table = format_table(res)
    (out / "benchmark.md").write_text(f"```\n{table}\n```\n")
    print(table)
    print(f"-> {out / 'benchmark.json'}")
    return 0

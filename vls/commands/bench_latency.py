"""``vls bench latency``: base, the default ``vls``, ``vls-no-mcmc`` (and any other methods) side
by side in one run, with a per-phase profile, the overlap measurement and a success-vs-latency
table read from an eval results file.

Every method's chunk is timed in the same interleaved loop (method after method per repeat), so
load on the machine hits them alike; ratios are to ``base``, the frozen policy's plain sampler
at the same B, horizon and step count. Phases come from the ``steer/*`` profiler ranges of one
profiled chunk per method: network (``steer/base_prediction``), reward + FK (``steer/reward``:
the adapter's kinematics, the program, its gradient and the task-space step), repulsion,
resampling, and the rest (step, guidance clip, re-noising, final scoring).

Overlap: a chunk of ``E`` executed actions lasts ``E · control_dt`` (8 × 0.1 s here). Computed
after the previous chunk ends (what the runner does today), the robot waits for every chunk's
whole compute time; computed while the previous chunk executes (real-time chunking, the executed
prefix fixed), it waits only for the part beyond ``E · control_dt``. For each method the bench
reports both shares of control steps spent waiting, from its measured chunk times (wall, and
CPU time of this process: what a core of its own would give on a shared machine), and the
real-time factor (median chunk time / ``E · control_dt``; ≤ 1 means the overlapped robot never
waits at the median).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from dataclasses import replace
from pathlib import Path

DEFAULT_COMPARE = "base,vls,vls-no-mcmc"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options ``vls bench latency`` adds to the common ones of ``vls.commands.bench``."""
    parser.add_argument("--compare", default=DEFAULT_COMPARE, metavar="M1,M2,...",
                        help=f"methods timed side by side (default {DEFAULT_COMPARE}; 'base' is the "
                             "plain sampler at the same B)")
    parser.add_argument("--kinematics", choices=["pk", "batched"], default="batched",
                        help="the joint->EE adapter's kinematics (JointToEETrajectory): batched "
                             "(default, as `vls run`) or pk (pytorch-kinematics); a method named "
                             "NAME+pk or NAME+batched in --compare runs NAME with that kinematics "
                             "beside the default")
    parser.add_argument("--results", metavar="FILE", default=None,
                        help="an eval results.json: adds its success-vs-latency table")
    parser.add_argument("--exec-steps", type=int, default=None,
                        help="executed actions per chunk for the overlap measurement (default: "
                             "the policy's n_action_steps)")
    parser.add_argument("--control-dt", type=float, default=0.1,
                        help="seconds per control step (default 0.1, the tabletop's 10 Hz)")


def overlap(chunk_ms: list[float], exec_steps: int, control_dt: float) -> dict:
    """Waiting shares for chunks of ``chunk_ms`` each followed by ``exec_steps`` executed actions.

    ``sequential``: the next chunk is computed after the current one has executed (the robot
    waits ``ceil(c / dt)`` control steps per chunk); ``overlapped``: computed while it executes
    (waits ``ceil(max(0, c - E·dt) / dt)``). Shares are waiting steps over all control steps.
    """
    dt_ms, budget = 1e3 * control_dt, 1e3 * control_dt * exec_steps
    seq = [math.ceil(c / dt_ms) for c in chunk_ms]
    ovl = [math.ceil(max(0.0, c - budget) / dt_ms) for c in chunk_ms]
    n = len(chunk_ms) * exec_steps
    return {
        "exec_steps": exec_steps, "control_dt": control_dt,
        "sequential_wait_share": round(sum(seq) / (n + sum(seq)), 4),
        "overlapped_wait_share": round(sum(ovl) / (n + sum(ovl)), 4),
        "chunks_that_wait_overlapped": round(sum(w > 0 for w in ovl) / len(ovl), 4),
        "real_time_factor": round(statistics.median(chunk_ms) / budget, 3),
    }


PHASES = {  # report name -> profiler ranges
    "network": ("steer/base_prediction",),
    "reward+FK": ("steer/reward",),
    "repulsion": ("steer/repulsion",),
    "resampling": ("steer/resample",),
}


def phase_split(ranges: dict[str, float]) -> dict[str, float]:
    """Profiler ``steer/*`` totals of one chunk -> the bench's phases plus ``other`` (the other
    ``steer/*`` ranges: step, guidance clip, MCMC re-noising, final scoring); the ranges do not
    nest, so the phases add up to the chunk's profiled time."""
    named = {k for keys in PHASES.values() for k in keys}
    out = {name: sum(ranges.get(k, 0.0) for k in keys) for name, keys in PHASES.items()}
    out["other"] = sum(v for k, v in ranges.items() if k not in named)
    return {k: round(v, 2) for k, v in out.items()}


def success_vs_latency(results: list[dict], latency: dict[str, dict] | None = None) -> list[dict]:
    """Rows of an eval ``results.json`` -> one row per (policy, method): successes / episodes
    over its cells, the median of its cells' ``chunk_ms_median``, and this run's latency ratio
    when the method was benchmarked."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in results:
        groups.setdefault((row.get("policy", "diffusion"), row["method"]), []).append(row)
    table = []
    for (policy, method), rows in sorted(groups.items()):
        n = sum(int(r["n"]) for r in rows)
        wins = sum(round(float(r["success_rate"]) * int(r["n"])) for r in rows)
        ms = [float(r["chunk_ms_median"]) for r in rows if r.get("chunk_ms_median") is not None]
        table.append({
            "policy": policy, "method": method, "cells": len(rows), "successes": wins,
            "episodes": n, "success_rate": round(wins / n, 3) if n else None,
            "episode_chunk_ms_median": round(statistics.median(ms), 1) if ms else None,
            "bench_ratio": (latency or {}).get(method, {}).get("ratio"),
        })
    return table


def run_latency(args: argparse.Namespace) -> int:
    import torch

    from vls.commands.bench import (
        BenchConfig,
        _policy,
        _profile,
        _steering_section,
        _task_pieces,
        _timed,
    )
    from vls.config import build_config, save_config, to_dict
    from vls.policies.adapters import JointToEETrajectory
    from vls.steering import SteeringConfig, load_preset, resolve_method, steer
    from vls.steering.sampler import step_plan

    torch.manual_seed(args.seed)
    if args.threads < 1:
        raise ValueError(f"--threads must be >= 1, got {args.threads}")
    torch.set_num_threads(args.threads)
    for name in ("B", "T", "steps", "repeats"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be >= 1, got {getattr(args, name)}")
    overrides = [o.removeprefix("steering.") for o in args.overrides]
    preset, _ = load_preset(args.preset)
    steering = build_config(SteeringConfig, None, overrides,
                            base={**to_dict(preset), **_steering_section(args.config)})
    steering = replace(steering, batch_size=args.B, num_steps=args.steps)
    device = torch.device(args.device)
    policy, policy_name = _policy(args, device)
    T = policy.horizon
    cond, adapter, reward_fn, reward_name = _task_pieces(args, policy, device)
    adapters = {"pk": adapter, "batched": adapter}
    if isinstance(adapter, JointToEETrajectory):
        adapters = {k: JointToEETrajectory(device, kinematics=k) for k in adapters}
        adapter = adapters[args.kinematics]

    names = [m.strip() for m in args.compare.split(",") if m.strip()]
    if "base" not in names:
        names.insert(0, "base")
    if args.method not in names:
        names.append(args.method)
    plain_cfg = replace(steering, guidance=False, fk=False, rbf=False, mcmc_steps=1,
                        mcmc_schedule=None, select="sample")
    cfgs = {"base": plain_cfg}
    for name in names:
        if name != "base":
            method = name.partition("+")[0]
            cfgs[name] = replace(resolve_method(method, steering)[0], batch_size=args.B)

    def chunk(name: str, seed: int) -> None:
        gen = torch.Generator(device=device).manual_seed(seed)
        rfn = None if name == "base" else reward_fn
        ad = adapters.get(name.partition("+")[2], adapter)
        steer(policy, cond, rfn, ad if rfn is not None else None, cfgs[name], generator=gen)

    def plan(cfg):
        return step_plan(cfg, policy.schedule, len(policy.schedule.grid(cfg.num_steps)))

    for i in range(args.warmup):
        for name in names:
            chunk(name, args.seed + i)
    times: dict[str, list[float]] = {name: [] for name in names}
    cpu: dict[str, list[float]] = {name: [] for name in names}
    for i in range(args.repeats):  # interleaved, so drift hits every method alike
        for name in names:
            c0 = time.process_time()
            times[name].append(_timed(lambda s, n=name: chunk(n, s), args.seed + 1000 + i, device))
            cpu[name].append(1e3 * (time.process_time() - c0))
    med = {name: statistics.median(v) for name, v in times.items()}
    cpu_med = {name: statistics.median(v) for name, v in cpu.items()}

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    exec_steps = args.exec_steps or int(getattr(policy, "n_action_steps", 8))
    methods: dict[str, dict] = {}
    profiles = []
    for name in names:
        ranges: dict[str, float] = {}
        if not args.no_profile:
            text, ranges = _profile(lambda s, n=name: chunk(n, s), args.seed, device)
            profiles.append(f"===== {name} =====\n{text}")
        cfg = cfgs[name]
        methods[name] = {
            "median_ms": round(med[name], 3), "ratio": round(med[name] / med["base"], 3),
            "cpu_ms": round(cpu_med[name], 3), "cpu_ratio": round(cpu_med[name] / cpu_med["base"], 3),
            "all_ms": [round(t, 3) for t in times[name]],
            "mcmc_steps": cfg.inner_steps(policy.schedule) if cfg.mcmc_schedule is None
            else cfg.mcmc_schedule,
            "mcmc_per_step": [p.mcmc for p in plan(cfg)],
            "network_passes": sum(p.mcmc for p in plan(cfg)),
            "phases_ms": phase_split(ranges) if ranges else {},
            "profile_ranges_ms": {k: round(v, 3) for k, v in ranges.items()},
            "overlap": overlap(times[name], exec_steps, args.control_dt),
            "overlap_cpu": overlap(cpu[name], exec_steps, args.control_dt),
        }
    if profiles:
        (out / "profile.txt").write_text("\n".join(profiles))
    main = methods[args.method]
    result = {
        "device": str(device), "B": args.B, "T": T, "steps": args.steps,
        "unsteered_ms": methods["base"]["median_ms"], "steered_ms": main["median_ms"],
        "ratio": main["ratio"], "method": args.method, "preset": args.preset,
        "policy": policy_name, "reward": reward_name, "mcmc_steps": main["mcmc_steps"],
        "kinematics": args.kinematics,
        "repeats": args.repeats, "threads": torch.get_num_threads(),
        "unsteered_ms_all": methods["base"]["all_ms"], "steered_ms_all": main["all_ms"],
        "phases_ms": main["profile_ranges_ms"], "methods": methods,
        "load_average": _load_average(),
    }
    if args.results:
        rows = json.loads(Path(args.results).read_text())
        result["success_vs_latency"] = success_vs_latency(rows, methods)
        result["results_file"] = str(args.results)
    (out / "latency.json").write_text(json.dumps(result, indent=2) + "\n")
    save_config(BenchConfig(steering=cfgs[args.method], preset=args.preset, policy=policy_name,
                            method=args.method, device=str(device), B=args.B, T=T,
                            steps=args.steps, repeats=args.repeats, warmup=args.warmup,
                            seed=args.seed), out / "config.yaml")
    print(format_tables(result))
    print(f"wrote {out / 'latency.json'}")
    return 0


def _load_average() -> list[float] | None:
    try:
        import os

        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return None


def format_tables(result: dict) -> str:
    """The latency, phase, overlap and (when read) success-vs-latency tables as text."""
    ms = result["methods"]
    lines = [
        f"policy: {result['policy']}   reward: {result['reward']}   device: {result['device']}   "
        f"threads: {result['threads']}   load: {result.get('load_average')}",
        f"B={result['B']} T={result['T']} steps={result['steps']} repeats={result['repeats']}",
        "",
        f"{'method':<22}{'passes':>7}{'median ms':>11}{'ratio':>7}{'CPU ms':>9}{'ratio':>7}"
        f"{'network':>9}{'reward+FK':>10}{'repulse':>8}{'resamp':>7}{'other':>7}",
    ]
    for name, row in ms.items():
        ph = row["phases_ms"]
        share = {k: (f"{v / sum(ph.values()):.0%}" if ph and sum(ph.values()) else "-")
                 for k, v in ph.items()} if ph else {}
        lines.append(f"{name:<22}{row['network_passes']:>7}{row['median_ms']:>11.1f}{row['ratio']:>7.2f}"
                     f"{row['cpu_ms']:>9.1f}{row['cpu_ratio']:>7.2f}"
                     + "".join(f"{share.get(k, '-'):>{w}}" for k, w in
                               (("network", 9), ("reward+FK", 10), ("repulsion", 8),
                                ("resampling", 7), ("other", 7))))
    lines += ["", "wall ms and CPU ms (this process) are medians of interleaved repeats; phase shares "
              "are of one profiled chunk per method (profiler on)", "",
              f"{'overlap (wall | CPU)':<22}{'RT factor':>14}{'wait, sequential':>20}"
              f"{'wait, overlapped':>20}"]
    for name, row in ms.items():
        o, c = row["overlap"], row["overlap_cpu"]
        lines.append(f"{name:<22}{o['real_time_factor']:>7.2f}{c['real_time_factor']:>7.2f}"
                     f"{o['sequential_wait_share']:>10.0%}{c['sequential_wait_share']:>10.0%}"
                     f"{o['overlapped_wait_share']:>10.0%}{c['overlapped_wait_share']:>10.0%}")
    lines.append("(CPU: the same chunks timed by this process's CPU time, what a core of its own "
                 "would give)")
    table = result.get("success_vs_latency")
    if table:
        lines += ["", f"success vs latency ({result['results_file']})",
                  f"{'policy':<10}{'method':<22}{'success':>12}{'chunk ms (episodes)':>21}"
                  f"{'bench ratio':>12}"]
        for r in table:
            ratio = "-" if r["bench_ratio"] is None else f"{r['bench_ratio']:.2f}"
            ep_ms = "-" if r["episode_chunk_ms_median"] is None else f"{r['episode_chunk_ms_median']:.0f}"
            lines.append(f"{r['policy']:<10}{r['method']:<22}"
                         f"{r['successes']:>6}/{r['episodes']:<5}{ep_ms:>21}{ratio:>12}")
    return "\n".join(lines) + "\n"

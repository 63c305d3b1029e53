"""``vls bench sandbox``: reward-sandbox timings, cold and warm validation, and the replayed
graph's reward + gradient against the same program run directly.

"Direct" runs each program's source in this process, which is acceptable only for programs you
trust: the built-in ones below, or your own with ``--programs DIR`` (e.g. the test corpus
``tests/rewards/corpus/valid`` of a checkout). Generated programs never run this way.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

HELP = "sandbox validation time (cold/warm) and replayed-graph vs direct reward+gradient time"

# Trusted programs in the paper's format (Appendix B): a weighted reach and a two-stage pick.
BUILTIN = {
    "reach_weighted": '''\
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    steps = torch.arange(T, device=action_sequence.device)
    weights = torch.where(steps >= int(0.7 * T), 3.0, 1.0)
    weights = weights / weights.sum()
    dists = torch.norm(action_sequence - keypoints[0], dim=-1)
    reward = -(dists ** 2 * weights).sum(dim=1)
    return reward.mean()
''',
    "pick_two_stages": '''\
num_stages = 2

def stage1_guidance(keypoints, action_sequence):
    above = keypoints[0] + torch.tensor([0.0, 0.0, 0.05])
    return -torch.norm(action_sequence[:, -1] - above, dim=-1).mean()

def stage2_guidance(keypoints, action_sequence):
    goal = keypoints[1] + torch.tensor([0.0, 0.0, 0.04])
    d = torch.norm(action_sequence - goal, dim=-1)
    return -(d ** 2).mean()
''',
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--programs", metavar="DIR", default=None,
                        help="folder of TRUSTED *.py reward programs (run directly in this "
                             "process for the comparison); default: two built-in programs")
    parser.add_argument("--B", type=int, default=20, help="particles (default 20)")
    parser.add_argument("--T", type=int, default=16, help="chunk horizon (default 16)")
    parser.add_argument("--K", type=int, default=15, help="keypoints (default 15)")
    parser.add_argument("--repeats", type=int, default=200, help="timed calls per program (default 200)")


def _median_ms(fn, repeats: int) -> float:
    for _ in range(min(10, repeats)):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def _sources(folder: str | None) -> dict[str, str]:
    if folder is None:
        return dict(BUILTIN)
    root = Path(folder)
    if not root.is_dir():
        raise FileNotFoundError(f"--programs {root} is not a folder")
    from vls.config import read_text_file

    found = {p.stem: read_text_file(p, "reward program") for p in sorted(root.glob("*.py"))}
    if not found:
        raise ValueError(f"--programs {root} holds no *.py files")
    return found


def run(args: argparse.Namespace) -> int:
    import torch

    from rewards import compile_program
    from rewards.pool import SandboxConfig, WorkerPool
    from rewards.static_check import check_source, compile_checked

    for name in ("B", "T", "K", "repeats"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be >= 1, got {getattr(args, name)}")
    torch.set_num_threads(1)
    sources = _sources(args.programs)
    start = time.perf_counter()
    pool = WorkerPool(SandboxConfig(pool_size=1))
    try:
        first = next(iter(sources.values()))
        compile_program(first, args.K, args.T, pool=pool)
        cold = time.perf_counter() - start
        warm = []
        for source in sources.values():
            start = time.perf_counter()
            compile_program(source, args.K, args.T, pool=pool)
            warm.append(time.perf_counter() - start)
        gen = torch.Generator().manual_seed(args.seed)
        keypoints = torch.rand(args.K, 3, generator=gen)
        traj = torch.rand(args.B, args.T, 3, generator=gen)
        rows = []
        for name, source in sources.items():
            prog = compile_program(source, args.K, args.T, pool=pool)
            fn = compile_checked(check_source(source), torch)["stage1_guidance"]

            def replay(prog=prog):
                x = traj.clone().requires_grad_(True)
                prog.reward(1, keypoints, x).sum().backward()

            def direct(fn=fn):
                x = traj.clone().requires_grad_(True)
                fn(keypoints, x).backward()

            a, b = _median_ms(replay, args.repeats), _median_ms(direct, args.repeats)
            rows.append({"program": name, "replay_ms": round(a, 4), "direct_ms": round(b, 4),
                         "ratio": round(a / b, 3)})
    finally:
        pool.close()
    result = {"B": args.B, "T": args.T, "K": args.K, "cold_validation_s": round(cold, 3),
              "warm_validation_ms_median": round(1e3 * statistics.median(warm), 1),
              "programs": rows, "ratio_median": statistics.median(r["ratio"] for r in rows)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sandbox_bench.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"cold validation (new pool: worker boot + first program): {cold:.2f} s")
    print(f"warm validation: median {result['warm_validation_ms_median']:.0f} ms over {len(warm)} programs")
    print(f"reward + gradient, B={args.B} T={args.T} K={args.K}, stage 1, median of {args.repeats}:")
    for r in rows:
        print(f"  {r['program']:30s} replay {r['replay_ms']:7.3f} ms   direct {r['direct_ms']:7.3f} ms"
              f"   x{r['ratio']:4.1f}")
    print(f"median ratio replay/direct: {result['ratio_median']:.2f}\n-> {out / 'sandbox_bench.json'}")
    return 0

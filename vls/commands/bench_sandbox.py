"""Sandbox timings: cold and warm validation, replayed graph vs direct execution.

    .venv/bin/python tests/rewards/bench_rewards_sandbox.py [--B 20 --T 16 --K 15]

Not collected by pytest. "Direct" runs the corpus programs in this process, which is only
acceptable because they are the project's own test programs.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import torch

from rewards import compile_program
from rewards.pool import SandboxConfig, WorkerPool
from rewards.static_check import check_source, compile_checked

VALID = sorted((Path(__file__).parent / "corpus" / "valid").glob("*.py"))


def median_ms(fn, repeats: int = 200) -> float:
    for _ in range(10):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--B", type=int, default=20)
    parser.add_argument("--T", type=int, default=16)
    parser.add_argument("--K", type=int, default=15)
    args = parser.parse_args()
    torch.set_num_threads(1)
    sources = [p.read_text() for p in VALID]

    start = time.perf_counter()
    pool = WorkerPool(SandboxConfig(pool_size=1))
    compile_program(sources[0], args.K, args.T, pool=pool)
    cold = time.perf_counter() - start
    warm = []
    for source in sources:
        start = time.perf_counter()
        compile_program(source, args.K, args.T, pool=pool)
        warm.append(time.perf_counter() - start)
    print(f"cold validation (new pool: worker boot + first program): {cold:.2f} s")
    print(f"warm validation: median {1e3 * statistics.median(warm):.0f} ms "
          f"(min {1e3 * min(warm):.0f}, max {1e3 * max(warm):.0f}) over {len(warm)} programs")

    gen = torch.Generator().manual_seed(0)
    keypoints = torch.rand(args.K, 3, generator=gen)
    traj = torch.rand(args.B, args.T, 3, generator=gen)
    ratios = []
    print(f"reward + gradient, B={args.B} T={args.T} K={args.K}, stage 1, median of 200:")
    for path, source in zip(VALID, sources, strict=True):
        prog = compile_program(source, args.K, args.T, pool=pool)
        fn = compile_checked(check_source(source), torch)["stage1_guidance"]

        def replay():
            x = traj.clone().requires_grad_(True)
            prog.reward(1, keypoints, x).sum().backward()  # noqa: B023 (timed inside this iteration)

        def direct():
            x = traj.clone().requires_grad_(True)
            fn(keypoints, x).backward()  # noqa: B023

        a, b = median_ms(replay), median_ms(direct)
        ratios.append(a / b)
        print(f"  {path.stem:30s} replay {a:6.3f} ms   direct {b:6.3f} ms   x{a / b:4.1f}")
    print(f"median ratio replay/direct: {statistics.median(ratios):.2f}")
    pool.close()


if __name__ == "__main__":
    main()

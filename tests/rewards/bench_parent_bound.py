"""The parent-side cost of accepted reward programs at the limits, at the deployment batch.

    .venv/bin/python tests/rewards/bench_parent_bound.py [--B 20]

Not collected by pytest. Each case is a program built to sit just under one bound of the
default ``GraphLimits`` (elements, FLOP-equivalents, ops). It is compiled through the real
sandbox (``reward_ms``: the call the parent timed before accepting), then loaded as data in a
fresh process, where reward+gradient calls at batch B are timed (the first, which builds the
cached batched graph, and the median of the next ten) and the growth of the peak resident
memory over the first call and over the ten after it (peak reset through
/proc/self/clear_refs, read from /proc/self/status).
A case the sandbox rejects is reported with its reason.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import torch

CASES = {
    "elements": """
num_stages = 1
def stage1_guidance(keypoints, action_sequence):
    x = action_sequence[:, :, :1].expand(-1, -1, 2500)
    y = torch.sin(x * 1.5)
    reward = -y.mean(dim=(1, 2)) - torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    return reward.mean()
""",
    "work": """
num_stages = 1
def stage1_guidance(keypoints, action_sequence):
    x = action_sequence.reshape(action_sequence.shape[0], 1, -1)[:, :, :1].expand(-1, 75, 75)
    y = torch.bmm(x, x)
    reward = -y.mean(dim=(1, 2)) - torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    return reward.mean()
""",
    "ops": """
num_stages = 1
def stage1_guidance(keypoints, action_sequence):
    r = torch.norm(action_sequence - keypoints[0], dim=-1).mean(dim=1)
    for i in range(180):
        r = r + 0.001 * torch.sin(action_sequence[:, i % 16, 0])
    return (-r).mean()
""",
}


def status_kb(field: str) -> int:
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(field + ":"))


def measure(program_json: str, batch: int) -> dict:
    """In a fresh process: load an accepted program as data, then time reward+gradient calls
    at ``batch`` and read the peak memory of the first call (which also builds the cached
    batched graph) and of the ten after it."""
    from rewards import RewardProgram

    torch.set_num_threads(1)
    prog = RewardProgram.from_dict(json.loads(program_json))
    keypoints, traj = torch.rand(15, 3), torch.rand(batch, 16, 3)
    times, growth = [], []
    for i in range(11):
        if i < 2:  # peaks of the first call and of the ten after it
            with open("/proc/self/clear_refs", "w") as fh:
                fh.write("5")  # reset the peak (VmHWM) to the current resident size
            growth.append(-status_kb("VmRSS"))
        x = traj.clone().requires_grad_(True)
        start = time.perf_counter()
        torch.autograd.grad(prog.reward(1, keypoints, x).sum(), x)
        times.append(1e3 * (time.perf_counter() - start))
        if i == 0:
            growth[0] += status_kb("VmHWM")
    growth[1] += status_kb("VmHWM")
    return {"first_call_ms": round(times[0], 1), "call_ms_median": round(statistics.median(
        times[1:]), 2), "first_call_peak_mb": round(growth[0] / 1024, 1),
        "later_calls_peak_mb": round(growth[1] / 1024, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--B", type=int, default=20)
    parser.add_argument("--measure", metavar="JSON", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        print(json.dumps(measure(args.measure, args.B)))
        return
    from rewards import ProgramRejected, compile_program
    from rewards.pool import SandboxConfig, WorkerPool

    torch.set_num_threads(1)
    with WorkerPool(SandboxConfig(pool_size=1, deployment_batch=args.B)) as pool:
        pool.warm_up()
        for name, source in CASES.items():
            started = time.perf_counter()
            try:
                prog = compile_program(source, 15, 16, pool=pool)
            except ProgramRejected as rej:
                print(json.dumps({"case": name, "accepted": False, "reason": rej.reason,
                                  "message": rej.message[:160]}))
                continue
            row = {"case": name, "accepted": True,
                   "validation_s": round(time.perf_counter() - started, 2), **prog.costs[0]}
            out = subprocess.run([sys.executable, __file__, "--B", str(args.B), "--measure",
                                  json.dumps(prog.to_dict())], capture_output=True, text=True,
                                 check=True)
            print(json.dumps({**row, **json.loads(out.stdout.strip().splitlines()[-1])}))


if __name__ == "__main__":
    main()

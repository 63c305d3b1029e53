"""``vls check-program FILE``: the sandbox's verdict on a reward program."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "validate a reward program in the sandbox and print the verdict"
DESCRIPTION = """\
Run a reward program (the VLS paper's format: `num_stages = N` and
stageN_guidance(keypoints, action_sequence) functions) through the sandbox: the static gate,
the locked-down worker process that probes every stage, and the traced-graph handoff. Prints
ACCEPTED with each stage's reward and gradient norm on a probe scene and what one reward call
costs this process (work and tensor elements per particle, milliseconds of a reward+gradient
call at the deployment batch) (exit 0), or REJECTED with the reason (syntax, structure,
forbidden, resource, contract, runtime) and a message naming the line and column (exit 1).
A sandbox that cannot start is an error (exit 2).

example:
  vls check-program my_reward.py --keypoints 15 --horizon 16
  vls check-program my_reward.py --set wall_seconds=60 --set isolation.memory_mb=4096
  vls check-program my_reward.py --trust-generated-code   # your own code only: no sandbox
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from vls.cli import add_common

    parser.add_argument("file", metavar="FILE", help="Python source of the reward program")
    parser.add_argument("--keypoints", type=int, default=15, metavar="K",
                        help="number of keypoints the program is written for (default 15)")
    parser.add_argument("--horizon", type=int, default=16, metavar="T",
                        help="trajectory length in steps (default 16)")
    parser.add_argument("--batch", type=int, default=20, metavar="B",
                        help="particles in the printed probe scene (default 20)")
    parser.add_argument("--trust-generated-code", action="store_true",
                        help="skip the worker and the graph handoff and run the code in this "
                             "process; OFF by default: never use it for VLM output")
    parser.add_argument("--json", action="store_true", help="print the verdict as JSON")
    add_common(parser)


def run(args) -> int:
    import torch

    from rewards import ProgramRejected, compile_program
    from rewards.isolation import kernel_summary
    from rewards.pool import SandboxConfig, WorkerPool, WorkerStartError
    from rewards.static_check import check_source
    from vls.config import build_config

    path = Path(args.file)
    if path.is_dir():
        raise ValueError(f"{path} is a directory; give the reward program's .py file")
    if not path.is_file():
        raise FileNotFoundError(f"reward program {path} does not exist")
    if args.keypoints < 1 or args.horizon < 1 or args.batch < 1:
        raise ValueError("--keypoints, --horizon and --batch must be >= 1")
    try:
        source = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a UTF-8 text file; a reward program is Python "
                         "source") from None
    config = build_config(SandboxConfig, args.config, args.overrides)
    if args.trust_generated_code:
        print("WARNING: --trust-generated-code: the program runs UNSANDBOXED in this process.",
              file=sys.stderr)
    pool = None
    try:
        try:
            check_source(source, config.static)  # static verdicts need no worker
            if not args.trust_generated_code:
                pool = WorkerPool(config)
            prog = compile_program(source, args.keypoints, args.horizon,
                                   trust=args.trust_generated_code, pool=pool, config=config)
        except ProgramRejected as rej:
            if args.json:
                print(json.dumps({"accepted": False, **rej.to_dict()}))
            else:
                print(f"REJECTED ({rej.reason}): {rej.message}")
                if rej.detail:
                    print(rej.detail)
            return 1
        except WorkerStartError as exc:
            print(f"vls check-program: error: the sandbox could not start: {exc}",
                  file=sys.stderr)
            return 2
    finally:
        if pool is not None:
            pool.close()

    stats = _probe_scene(prog, args, torch)
    if args.json:
        print(json.dumps({"accepted": True, "num_stages": prog.num_stages,
                          "trusted": prog.trusted, "validation_seconds": prog.validation_seconds,
                          "stages": stats, "costs": prog.costs,
                          "isolation": prog.isolation}))
        return 0
    mode = "trusted, in-process" if prog.trusted else "sandboxed, graph replay"
    print(f"ACCEPTED: {prog.num_stages} stage(s), {mode}, validated in "
          f"{prog.validation_seconds:.2f} s")
    print(f"probe scene: K={args.keypoints} keypoints, B={args.batch} trajectories, "
          f"T={args.horizon} steps, seed {args.seed}")
    print(f"{'stage':>5}  {'mean reward':>12}  {'min':>10}  {'max':>10}  {'grad norm':>10}")
    for row in stats:
        print(f"{row['stage']:>5}  {row['mean_reward']:>12.5g}  {row['min_reward']:>10.4g}  "
              f"{row['max_reward']:>10.4g}  {row['grad_norm']:>10.4g}")
    for stage, cost in enumerate(prog.costs, start=1):
        print(f"stage {stage} cost: {cost['work']} FLOP-equivalents and {cost['elements']} "
              f"tensor elements per particle, {cost['nodes']} ops; reward+gradient at "
              f"B={cost['batch']}: {cost['reward_ms']:.2f} ms")
    if prog.isolation:
        print("sandbox: " + "; ".join(kernel_summary(prog.isolation).splitlines()))
    return 0


def _probe_scene(prog, args, torch) -> list[dict]:
    from rewards.probe import ProbeConfig, probe_scenes

    cfg = ProbeConfig(batch=max(args.batch, 2), scenes=1, seed=args.seed)
    keypoints, traj = probe_scenes(args.keypoints, args.horizon, cfg, seed_offset=104729)[0]
    traj = traj[: args.batch].clone().requires_grad_(True)
    rows = []
    for stage in range(1, prog.num_stages + 1):
        reward = prog.reward(stage, keypoints, traj)
        (grad,) = torch.autograd.grad(reward.sum(), traj)
        reward = reward.detach()
        rows.append({"stage": stage, "mean_reward": float(reward.mean()),
                     "min_reward": float(reward.min()), "max_reward": float(reward.max()),
                     "grad_norm": float(grad.norm())})
    return rows

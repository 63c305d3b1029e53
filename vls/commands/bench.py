"""``vls bench {latency,perception,sim,base,sandbox}``: every benchmark of the project.

``latency`` (steered vs unsteered chunk time, side by side, with a profile) lives here; the
others are ``vls/commands/bench_<name>.py``, each with ``HELP``, ``add_arguments`` and ``run``.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import logging
import pstats
import time
from dataclasses import dataclass
from typing import Any

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "benchmarks: latency (steered vs unsteered chunk), perception, sim, base, sandbox"
DESCRIPTION = """\
  vls bench latency      steered vs unsteered chunk time, side by side (latency.json)
  vls bench perception   perception accuracy and latency over seeded scenes (benchmark.json)
  vls bench sim          physics steps/s and render ms of the world (sim_bench.json)
  vls bench base         the frozen base policies alone: valid / named success (base_eval.json)
  vls bench sandbox      reward-sandbox validation and replay timings (sandbox_bench.json)

`vls bench NAME --help` explains each.
"""

OTHERS = {"perception": "bench_perception", "sim": "bench_sim", "base": "bench_base",
          "sandbox": "bench_sandbox"}

LATENCY_DESCRIPTION = """\
Time one action chunk of the frozen base policy alone (B particles, plain sampler: 'base') and
of each steered method in --compare (default base,vls,vls-no-mcmc), interleaved in one run at
the same B, horizon and step count, and report medians, ratios to base, a per-phase profile
(network, reward + FK, repulsion, resampling, other), the overlap measurement (share of control
steps the robot would wait with the next chunk computed after / while the current one executes)
and, with --results FILE (an eval results.json), a success-vs-latency table. The policy is the
bundled checkpoint (--checkpoint NAME|DIR, default <policy>_touch_cube); without one, an
untrained network of the same architecture (same cost), or --toy for the analytic
Gaussian-mixture policy. The reward is a touch-the-red-cube program compiled by the sandbox
(rewards.compile_program) scored through the joint->EE adapter; when the sandbox is unavailable
the same program runs as direct torch code. See vls/commands/bench_latency.py.

Steering options: --preset NAME (default tabletop, the one `vls run` uses; calvin, libero_pro,
real_world: the paper's Table 2 columns), then --config FILE and --set steering.KEY=VALUE.
--B and --steps always win over the preset, so every side runs the same batch and step count.
Writes DIR/latency.json {device, B, T, steps, unsteered_ms, steered_ms, ratio (of --method),
methods: {name: {median_ms, ratio, phases_ms, overlap, ...}}, ...}, DIR/profile.txt and
DIR/config.yaml.

example:
  vls bench latency --policy diffusion --device cpu --B 20 --T 16 --steps 10 --out outputs/bench
"""

TOUCH_RED = '''\
# Task breakdown:
# Stage 1: move the gripper to the red cube
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    T = action_sequence.shape[1]
    steps = torch.arange(T, device=action_sequence.device)
    weights = torch.where(steps >= int(0.7 * T), torch.tensor(3.0, device=action_sequence.device),
                          torch.tensor(1.0, device=action_sequence.device))
    weights = weights / weights.sum()
    target_idx = torch.tensor([0], dtype=torch.long, device=keypoints.device)
    target = keypoints[target_idx][0]
    dists = torch.norm(action_sequence - target, dim=-1)
    reward = -(dists ** 2 * weights).sum(dim=1)
    return reward.mean()
'''


@dataclass
class BenchConfig:
    """Resolved options of one latency benchmark (written beside latency.json)."""

    steering: Any  # SteeringConfig of the steered side
    preset: str
    policy: str
    method: str
    device: str
    B: int
    T: int
    steps: int
    repeats: int
    warmup: int
    seed: int


def add_arguments(parser: argparse.ArgumentParser) -> None:
    import importlib

    sub = parser.add_subparsers(dest="what", metavar="WHAT", required=True)
    latency = sub.add_parser("latency", help="steered vs unsteered chunk latency",
                             description=LATENCY_DESCRIPTION,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
    _latency_arguments(latency)
    for name, module in OTHERS.items():
        mod = importlib.import_module(f"vls.commands.{module}")
        p = sub.add_parser(name, help=mod.HELP, description=mod.__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        p.add_argument("--out", default=f"outputs/bench_{name}", metavar="DIR",
                       help=f"output folder (default outputs/bench_{name})")
        p.add_argument("-v", "--verbose", action="store_true", help="debug logging")
        p.set_defaults(_bench=mod)


def _latency_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", choices=["diffusion", "flow"], default="diffusion",
                        help="base policy kind (default diffusion)")
    parser.add_argument("--checkpoint", metavar="NAME|DIR", default=None,
                        help="policy checkpoint (default: bundled <policy>_touch_cube if present)")
    parser.add_argument("--toy", action="store_true",
                        help="use the analytic Gaussian-mixture toy policy instead of the U-Net")
    parser.add_argument("--device", default="cpu", help="torch device (default cpu)")
    parser.add_argument("--B", type=int, default=20, help="particles per chunk (default 20)")
    parser.add_argument("--T", type=int, default=16,
                        help="chunk horizon (default 16; a checkpoint fixes its own)")
    parser.add_argument("--steps", type=int, default=10, help="denoising steps (default 10)")
    parser.add_argument("--method", default="vls",
                        help="the steered method latency.json's steered_ms / ratio report (default "
                             "vls; see vls.steering.methods); --compare times others beside it")
    parser.add_argument("--preset", default="tabletop",  # names checked by load_preset (no torch here)
                        help="steering preset the steered side starts from: tabletop (default), "
                             "calvin, libero_pro or real_world")
    parser.add_argument("--repeats", type=int, default=10, help="timed chunks per side (default 10)")
    parser.add_argument("--warmup", type=int, default=2, help="untimed chunks first (default 2)")
    parser.add_argument("--threads", type=int, default=1,
                        help="torch CPU threads (default 1; this machine's cores are shared)")
    parser.add_argument("--no-profile", action="store_true", help="skip the profiler pass")
    from vls.commands.bench_latency import add_arguments as add_latency_arguments

    add_latency_arguments(parser)
    add_common(parser, out="outputs/bench")


def run(args: argparse.Namespace) -> int:
    if getattr(args, "_bench", None) is not None:
        return args._bench.run(args)
    from vls.commands.checks import check_device

    check_device(args.device)
    from vls.commands.bench_latency import run_latency

    return run_latency(args)


def _steering_section(path: str | None) -> dict:
    """``--config`` may be a steering preset (with a ``steering:`` section) or a flat mapping."""
    if path is None:
        return {}
    from vls.config import load_yaml

    data = load_yaml(path)
    if "steering" in data:
        return dict(data["steering"] or {})
    return {k: v for k, v in data.items() if k != "controller"}


def _policy(args, device):
    """The benchmarked policy and a name for it (checkpoint, untrained U-Net, or toy)."""
    import torch

    if args.toy:
        from vls.steering.toy import GaussianMixturePolicy

        D = 8
        gen = torch.Generator().manual_seed(args.seed)
        means = 0.5 * torch.randn((4, args.T, D), generator=gen)
        pol = GaussianMixturePolicy(means, [0.2] * 4, [0.25] * 4, kind=args.policy, device=device)
        return pol, f"toy Gaussian mixture ({args.policy})"
    from vls.policies import PolicyConfig, load_policy, make_policy

    name = args.checkpoint or f"{args.policy}_touch_cube"
    try:
        pol = load_policy(name, device)
        label = f"checkpoint {name}"
    except FileNotFoundError:
        if args.checkpoint is not None:
            raise
        logger.warning("no bundled checkpoint %r yet: timing an untrained %s U-Net of the default "
                       "architecture (same cost)", name, args.policy)
        pol = make_policy(PolicyConfig(kind=args.policy, horizon=args.T), device)
        pol.eval()
        pol.requires_grad_(False)
        label = f"untrained {args.policy} U-Net (PolicyConfig defaults)"
    if pol.kind != args.policy:
        raise ValueError(f"--policy {args.policy} but the checkpoint holds a {pol.kind} policy")
    if args.checkpoint is not None and pol.horizon != args.T:
        logger.warning("the checkpoint fixes T=%d (ignoring --T %d)", pol.horizon, args.T)
    return pol, label


def _task_pieces(args, policy, device):
    """(cond, adapter, reward_fn, reward label) for the benchmark."""
    import torch

    if args.toy:
        from vls.steering.toy import PlanarTrajectory

        target = torch.tensor([0.5, 0.0, 0.0], device=device)

        def toy_reward(traj):
            return -((traj - target) ** 2).sum(-1).mean(-1)

        return policy.encode(), PlanarTrajectory(), toy_reward, "toy quadratic"
    from sim import make_env
    from vls.policies.adapters import JointToEETrajectory

    env = make_env("touch_cube", seed=args.seed)
    obs = env.reset(seed=args.seed)
    cond = policy.encode(obs)
    keypoints = torch.as_tensor(obs["objects"][obs["object_mask"] > 0][:, :3], device=device)
    adapter = JointToEETrajectory(device)
    try:
        from rewards import compile_program

        prog = compile_program(TOUCH_RED, num_keypoints=keypoints.shape[0], horizon=policy.horizon)

        def program_reward(traj):
            return prog.reward(1, keypoints, traj)

        return cond, adapter, program_reward, "compiled program (rewards.compile_program)"
    except Exception as exc:  # sandbox missing, unfinished or refusing: time the same math
        logger.warning("reward sandbox unavailable (%s: %s); running the same program as direct "
                       "torch code", type(exc).__name__, exc)

    def direct_reward(traj):
        return touch_reward_direct(keypoints, traj)

    return cond, adapter, direct_reward, "direct torch (sandbox unavailable)"


def touch_reward_direct(keypoints, traj):
    """``TOUCH_RED`` stage 1 as trusted torch code, per particle: ``(K,3), (B,T,3) -> (B,)``."""
    import torch

    T = traj.shape[1]
    steps = torch.arange(T, device=traj.device)
    weights = torch.where(steps >= int(0.7 * T), 3.0, 1.0).to(traj.dtype)
    weights = weights / weights.sum()
    dists = torch.norm(traj - keypoints[0], dim=-1)
    return -(dists**2 * weights).sum(dim=1)


def _sync(device) -> None:
    if device.type == "cuda":
        import torch

        torch.cuda.synchronize(device)


def _timed(fn, seed: int, device) -> float:
    _sync(device)
    t0 = time.perf_counter()
    fn(seed)
    _sync(device)
    return (time.perf_counter() - t0) * 1e3


def _profile(steered, seed: int, device) -> tuple[str, dict[str, float]]:
    """torch.profiler table + per-phase totals (``steer/*`` ranges) + a cProfile summary."""
    from torch.profiler import ProfilerActivity, profile

    acts = [ProfilerActivity.CPU] + ([ProfilerActivity.CUDA] if device.type == "cuda" else [])
    with profile(activities=acts) as prof:
        steered(seed)
        _sync(device)
    events = prof.key_averages()
    phases = {e.key: e.cpu_time_total / 1e3 for e in events if e.key.startswith("steer/")}
    table = events.table(sort_by="cpu_time_total", row_limit=18)
    pr = cProfile.Profile()
    pr.enable()
    steered(seed)
    _sync(device)
    pr.disable()
    buf = io.StringIO()
    pstats.Stats(pr, stream=buf).sort_stats("cumulative").print_stats(18)
    text = ("torch.profiler, one steered chunk (sorted by CPU time):\n" + table
            + "\ncProfile, one steered chunk (cumulative):\n" + buf.getvalue())
    return text, phases

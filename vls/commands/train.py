"""``vls train``: train a diffusion or flow-matching base policy on demonstration data."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "train a diffusion or flow-matching base policy on demos"
DESCRIPTION = """\
Train a frozen base policy (temporal U-Net on proprioception + object slots, action chunks of
16 joint targets + gripper) on a demo file written by `vls demos`. Options come from the preset
configs/policies/<policy>.yaml, then --config, then --set (e.g. --set train.steps=2000
--set policy.down_dims=[32,64,128]). The run is seeded and resumes from DIR/train_state.pt when
run again with the same options. DIR receives config.json + model.safetensors (the checkpoint
that `load_policy(DIR)` reads), provenance.json, train_config.yaml and training_curve.png.

example:
  nice vls train --policy diffusion --data data/touch_cube/demos.hdf5 \\
      --out checkpoints/diffusion_touch_cube --seed 0
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", choices=["diffusion", "flow"], required=True,
                        help="which base policy to train")
    parser.add_argument("--data", required=True, metavar="FILE", help="demos.hdf5 from `vls demos`")
    parser.add_argument("--steps", type=int, default=None, help="optimizer steps (train.steps)")
    parser.add_argument("--device", default="cpu", help="torch device (default cpu)")
    parser.add_argument("--no-resume", action="store_true",
                        help="start over even if DIR holds a train_state.pt")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved options and exit")
    add_common(parser, out="outputs/train")


def resolve_config(args: argparse.Namespace):
    """Preset for ``--policy`` <- ``--config`` <- ``--set`` <- ``--steps``; returns TrainRunConfig."""
    from vls.config import build_config, to_dict
    from vls.policies.training import TrainRunConfig
    from vls.resources import config_path

    preset = build_config(TrainRunConfig, config_path(f"policies/{args.policy}.yaml"))
    base = to_dict(preset)
    overrides = list(args.overrides)
    if args.steps is not None:
        overrides.append(f"train.steps={args.steps}")
    cfg = build_config(TrainRunConfig, args.config, overrides, base=base)
    if cfg.policy.kind != args.policy:
        raise ValueError(
            f"--policy {args.policy} conflicts with policy.kind={cfg.policy.kind!r} from the config; "
            "drop one of them"
        )
    return cfg


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from vls.policies.training import train_policy

    cfg = resolve_config(args)
    if args.print_config:
        import yaml

        from vls.config import to_dict

        print(yaml.safe_dump(to_dict(cfg), sort_keys=False), end="")
        return 0
    from vls.commands.checks import check_device, existing_file

    check_device(args.device)
    existing_file(args.data, "demo file")
    out = Path(args.out)
    bars = []

    def progress(step: int, loss: float) -> None:
        if not bars:  # created on the first step, so input errors print without a bar
            bars.append(tqdm(total=cfg.train.steps, initial=step - 1, desc=f"train {args.policy}",
                             unit="step", dynamic_ncols=True,
                             mininterval=0.5 if sys.stderr.isatty() else 30.0))
        bars[0].update(1)
        if step % 10 == 0:
            bars[0].set_postfix(loss=f"{loss:.4f}", refresh=False)

    try:
        result = train_policy(cfg, args.data, out, seed=args.seed, device=args.device,
                              resume=not args.no_resume, progress=progress)
    finally:
        for bar in bars:
            bar.close()
    rows = [
        ("policy", args.policy), ("data", args.data), ("out", str(result.out_dir)),
        ("steps", str(result.steps)), ("resumed from", str(result.resumed_from)),
        ("final loss", f"{result.final_loss:.5f}"), ("wall time", f"{result.wall_time_s / 60:.1f} min"),
        ("CPU time", f"{result.cpu_time_s / 60:.1f} min (all threads)"),
    ]
    if result.cpu_steal_share is not None:
        rows.append(("CPU steal", f"{100 * result.cpu_steal_share:.0f}% of the machine's CPU time "
                                  "went to other guests (this session)"))
    width = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:<{width}}  {v}" for k, v in rows))
    return 0

"""The ``vls`` command line: one program, one module per subcommand under ``vls/commands``.

Each command module defines ``HELP`` (one line), ``DESCRIPTION`` (a paragraph with an example),
``add_arguments(parser)`` and ``run(args) -> int``. Heavy dependencies (torch, mujoco, open3d) are imported inside ``run``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

# Subcommand name -> module under vls.commands, in the order a new user meets them.
COMMANDS = {
    "demos": "demos",
    "train": "train",
    "perceive": "perceive",
    "check-program": "check_program",
    "run": "run",
    "replay": "replay",
    "eval": "evaluate",
    "bench": "bench",
}

EPILOG = """\
typical session:
  vls demos --task touch_cube --episodes 200 --seed 0 --out data/touch   # expert play data
  vls train --policy diffusion --data data/touch/demos.hdf5 --out ckpt/diff
  vls perceive --task touch_cube --perturbation position --seed 3 --out out/perceive
  vls run --task touch_cube --instruction "touch the red cube" --method vls --episodes 5
  vls eval --suite configs/suites/quick.yaml --backend local --out out/eval

every command takes --config FILE and --set key=value; `vls COMMAND --help` explains each.
"""


def add_common(parser: argparse.ArgumentParser, *, out: str | None = None) -> None:
    """Options every configurable command shares."""
    parser.add_argument("--config", metavar="FILE", help="YAML file with option values")
    parser.add_argument(
        "--set", dest="overrides", metavar="KEY=VALUE", action="append", default=[],
        help="override one option, e.g. --set steering.batch_size=10 (repeatable)",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    if out is not None:
        parser.add_argument("--out", default=out, metavar="DIR", help=f"output folder (default {out})")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")


def _load(module: str):
    return importlib.import_module(f"vls.commands.{module}")


def build_parser(commands: dict[str, str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vls",
        description="Steer a frozen diffusion or flow-matching robot policy at test time with "
        "VLM-written differentiable reward programs (Vision-Language Steering).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in commands.items():
        mod = _load(module)
        p = sub.add_parser(
            name, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP),
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    parser = build_parser(COMMANDS)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    logging.basicConfig(
        level=logging.DEBUG if getattr(args, "verbose", False) else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    logging.getLogger("OpenGL").setLevel(logging.WARNING)  # PyOpenGL's import chatter
    try:
        return int(args._module.run(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f"vls {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

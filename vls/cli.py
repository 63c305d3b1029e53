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
    "vlm": "vlm",
    "list": "listing",
    "docs": "docs",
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


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("vls")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser(commands: dict[str, str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="vls",
        description="Steer a frozen diffusion or flow-matching robot policy at test time with "
        "VLM-written differentiable reward programs (Vision-Language Steering).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"vls {version()}")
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
    args._argv = list(argv) if argv is not None else sys.argv[1:]
    verbose = getattr(args, "verbose", False)
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    logging.getLogger("OpenGL").setLevel(logging.WARNING)  # PyOpenGL's import chatter
    try:
        code = int(args._module.run(args) or 0)
        if argv is None:  # the program itself: its clean-up at exit (sandbox workers, pools) runs
            import signal  # to the end; a late Ctrl-C no longer prints an atexit traceback

            signal.signal(signal.SIGINT, signal.SIG_IGN)
        return code
    except KeyboardInterrupt:
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C during clean-up is quiet
        hook = getattr(args._module, "interrupted", None)
        try:
            message = hook(args) if hook is not None else "interrupted"
        except Exception:  # noqa: BLE001 (the count is a courtesy; the exit code is what matters)
            message = "interrupted"
        print(f"\nvls {args.command}: {message}", file=sys.stderr, flush=True)
        return 130
    except Exception as exc:  # noqa: BLE001 (one line for the user; -v shows the traceback)
        if verbose:
            raise
        code, message = explain(exc)
        print(f"vls {args.command}: error: {message}", file=sys.stderr)
        return code


def explain(exc: BaseException) -> tuple[int, str]:
    """(exit code, one-line message) for an exception that reached the command line.

    Bad input (ValueError, a missing or unusable file) exits 2; everything else exits 1 and
    names its type, with ``-v`` for the traceback.
    """
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if _out_of_memory(exc):
        return 1, ("out of memory: the run asked for more than this machine has; lower "
                   "--set steering.batch_size (particles per chunk, the paper uses 10-20) or "
                   f"steering.num_steps ({text[:160]})")
    if isinstance(exc, (ValueError, FileNotFoundError, NotADirectoryError, IsADirectoryError,
                        PermissionError, UnicodeDecodeError)):
        return 2, text
    if isinstance(exc, ImportError):
        return 1, f"{text} (a missing optional part? see README: Install)"
    return 1, f"{type(exc).__name__}: {text} (run with -v for the traceback)"


def _out_of_memory(exc: BaseException) -> bool:
    if isinstance(exc, MemoryError):
        return True
    name = type(exc).__name__
    text = str(exc)
    return name == "OutOfMemoryError" or (isinstance(exc, RuntimeError) and (
        "out of memory" in text or "can't allocate memory" in text or "not enough memory" in text))


if __name__ == "__main__":
    sys.exit(main())

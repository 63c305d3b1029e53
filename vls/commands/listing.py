"""``vls list``: what exists, one name per line (tasks, methods, perturbations, presets,
policies, backends)."""

from __future__ import annotations

import argparse

HELP = "list tasks, methods, perturbations, presets, policies or backends, one per line"
DESCRIPTION = """\
Print the names a command accepts, one per line, so scripts can loop over them:

  vls list tasks           # --task of run / perceive / demos, tasks: of a suite
  vls list methods         # --method: base, vls, the ablations, the baselines, plug-ins
  vls list perturbations   # --perturbation
  vls list presets         # steering presets (--set preset=NAME; configs/steering/)
  vls list policies        # bundled checkpoints (--policy NAME) and the kinds diffusion, flow
  vls list backends        # VLM backends (--vlm) and eval backends (--backend)
"""

WHAT = ("tasks", "methods", "perturbations", "presets", "policies", "backends")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("what", choices=WHAT, help="what to list")
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")


def names(what: str) -> list[str]:
    if what == "tasks":
        from sim import TASKS

        return sorted(TASKS)
    if what == "perturbations":
        from sim import PERTURBATIONS

        return sorted(PERTURBATIONS)
    if what == "methods":
        from vls.steering.methods import METHODS

        return sorted(METHODS)
    if what == "presets":
        from vls.resources import config_path

        return sorted(p.stem for p in config_path("steering").glob("*.yaml"))
    if what == "policies":
        from vls.resources import checkpoint_path

        root = checkpoint_path("diffusion_touch_cube").parent
        bundled = sorted(p.name for p in root.iterdir() if (p / "config.json").exists())
        return ["diffusion", "flow"] + bundled
    if what == "backends":
        return [f"vlm: {name}" for name in _vlm_backends()] + ["eval: local", "eval: ray"]
    raise ValueError(f"unknown list {what!r}; choose from {list(WHAT)}")


def _vlm_backends() -> list[str]:
    from rewards.vlm.registry import VLM_BACKENDS

    return sorted(VLM_BACKENDS)


def run(args: argparse.Namespace) -> int:
    print("\n".join(names(args.what)))
    return 0

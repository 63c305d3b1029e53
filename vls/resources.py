"""Paths to package data (prompts/, configs/, checkpoints/) that resolve without a working directory."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def _root(package: str) -> Path:
    return Path(str(resources.files(package)))


def prompt_path(name: str) -> Path:
    """``prompt_path("reward_generation.txt")`` -> the bundled template file."""
    return _existing(_root("prompts") / name, "prompt template")


def config_path(relative: str) -> Path:
    """``config_path("steering/calvin.yaml")`` -> the bundled preset."""
    return _existing(_root("configs") / relative, "config preset")


def checkpoint_path(name: str) -> Path:
    """``checkpoint_path("diffusion_touch_cube")`` -> folder of a bundled reference checkpoint."""
    return _existing(_root("checkpoints") / name, "checkpoint")


def _existing(path: Path, what: str) -> Path:
    if not path.exists():
        choices = sorted(p.name for p in path.parent.iterdir()) if path.parent.exists() else []
        raise FileNotFoundError(f"no {what} {path.name!r} in {path.parent}; available: {choices}")
    return path

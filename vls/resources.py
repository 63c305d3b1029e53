"""Paths to package data (prompts/, configs/, checkpoints/) that resolve without a working directory."""

from __future__ import annotations

import importlib
from importlib import resources
from pathlib import Path


def _root(package: str) -> Path:
    try:
        return Path(str(resources.files(package)))
    except NotADirectoryError:
        # Data-only folders are namespace packages; under a setuptools editable install their
        # __path__ also holds the finder's placeholder entry, which importlib.resources rejects.
        module = importlib.import_module(package)
        dirs = [Path(p) for p in module.__path__ if Path(p).is_dir()]
        if not dirs:
            raise
        return dirs[0]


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
        choices = sorted(p.name for p in path.parent.iterdir()
                         if not p.name.startswith((".", "_"))) if path.parent.exists() else []
        raise FileNotFoundError(f"no {what} {path.name!r} in {path.parent}; available: {choices}")
    return path

"""Which code measured a result: the git commit of the checkout holding this package."""

from __future__ import annotations

import subprocess
from pathlib import Path

COMMIT_FILE = "commit.txt"  # written by a sweep into its output folder when it starts


def code_commit() -> str:
    """``"<short sha>"``, with " (with uncommitted changes)" when the checkout is dirty, or
    "unknown (not a git checkout)" for an installed package."""
    here = Path(__file__).resolve().parents[2]
    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             timeout=10, check=True, cwd=here).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "-uno"], capture_output=True,
                               text=True, timeout=10, cwd=here).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"
    return f"{sha}{' (with uncommitted changes)' if dirty else ''}"


def measured_commit(folder: str | Path) -> str:
    """The commit a sweep folder's results were measured at (its ``commit.txt``); for folders
    written before sweeps recorded it, the current commit, said so."""
    path = Path(folder) / COMMIT_FILE
    if path.exists():
        return path.read_text().strip()
    return f"{code_commit()} (read when the page was written; the sweep did not record its own)"

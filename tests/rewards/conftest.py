"""Shared fixtures for the reward-program tests: one warm sandbox pool per test session."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

CORPUS = Path(__file__).parent / "corpus"
EXPECT_RE = re.compile(r"^# expect: (\w+)\s*$", re.MULTILINE)
K, T = 15, 16  # keypoints and horizon the corpus programs are written for


def corpus_files(kind: str) -> list[Path]:
    return sorted((CORPUS / kind).glob("*.py"))


def expected_reason(path: Path) -> str:
    first = path.read_text().splitlines()[0] if path.read_text() else ""
    match = EXPECT_RE.match(first)
    if match is None:
        raise ValueError(f"{path.name}: first line must be '# expect: <reason>'")
    return match.group(1)


@pytest.fixture(scope="session")
def sandbox_canary(tmp_path_factory) -> Path:
    """Parent folder of every test worker's working directory; must end up empty."""
    return tmp_path_factory.mktemp("sandbox-canary")


@pytest.fixture(scope="session")
def sandbox_pool(sandbox_canary):
    """Two warm workers with short budgets, shared by every sandbox test."""
    from rewards.pool import SandboxConfig, WorkerPool

    config = SandboxConfig(pool_size=2, cpu_seconds=2.0, wall_seconds=60.0,
                           workdir_parent=str(sandbox_canary))
    pool = WorkerPool(config)
    pool.warm_up()
    yield pool
    pool.close()

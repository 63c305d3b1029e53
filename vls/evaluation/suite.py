"""Evaluation suites: a YAML grid of tasks × instructions × perturbations × methods × policies.

Example (``configs/suites/quick.yaml``)::

    tasks:
      - {task: touch_cube, instructions: ["touch the red cube"]}
    perturbations: [none, position]
    methods: [base, vls]
    policies: [diffusion]          # optional, default [diffusion]
    episodes: 10                   # per cell
    seed: 0                        # episode i of every cell uses seed + i (same scenes per cell)
    overrides: ["steering.num_steps=10"]   # --set style, applied to every episode's run config
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from vls.config import from_dict, load_yaml, parse_override


def _names(values: list[str], what: str) -> None:
    if not values:
        raise ValueError(f"suite: {what} must list at least one name")
    bad = [v for v in values if not isinstance(v, str) or not v.strip()]
    if bad:
        raise ValueError(f"suite: {what} holds empty or non-text names {bad!r}")
    dupes = sorted({v for v in values if values.count(v) > 1})
    if dupes:
        raise ValueError(f"suite: {what} lists {dupes} more than once")


@dataclass
class SuiteTask:
    """One task of the grid with the instruction(s) to evaluate it under."""

    task: str
    instructions: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.task:
            raise ValueError("suite: a task entry needs a task name, e.g. {task: touch_cube, instructions: [...]}")
        if not self.instructions:
            raise ValueError(
                f"suite: task {self.task!r} needs instructions, e.g. instructions: [\"touch the red cube\"]"
            )
        _names(self.instructions, f"instructions of {self.task!r}")


@dataclass
class SuiteConfig:
    """A sweep definition; every cell runs ``episodes`` independent episode jobs."""

    tasks: list[SuiteTask] = field(default_factory=list)
    perturbations: list[str] = field(default_factory=lambda: ["none"])
    methods: list[str] = field(default_factory=lambda: ["base", "vls"])
    policies: list[str] = field(default_factory=lambda: ["diffusion"])
    episodes: int = 10
    seed: int = 0
    overrides: list[str] = field(default_factory=list)
    save_episodes: bool = False  # write each episode's recording/video/transcript under cells/
    name: str = ""

    def __post_init__(self) -> None:
        if not self.tasks:
            raise ValueError("suite: `tasks` must list at least one {task: NAME, instructions: [...]} entry")
        _names([t.task for t in self.tasks], "tasks")
        _names(self.perturbations, "perturbations")
        _names(self.methods, "methods")
        _names(self.policies, "policies")
        if self.episodes < 1:
            raise ValueError(f"suite: episodes must be >= 1 per cell, got {self.episodes}")
        if self.seed < 0:
            raise ValueError(f"suite: seed must be >= 0, got {self.seed}")
        for text in self.overrides:
            parse_override(text)  # raises on a malformed entry

    @property
    def num_cells(self) -> int:
        n_instr = sum(len(t.instructions) for t in self.tasks)
        return n_instr * len(self.perturbations) * len(self.methods) * len(self.policies)

    @property
    def num_episodes(self) -> int:
        return self.num_cells * self.episodes


def load_suite(path: str | Path, overrides: list[str] | None = None) -> SuiteConfig:
    """Read a suite YAML; ``overrides`` (from ``--set``) are appended to its run-config overrides."""
    data = load_yaml(path)
    if overrides:
        data["overrides"] = list(data.get("overrides") or []) + list(overrides)
    try:
        return from_dict(SuiteConfig, data)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"suite file {path}: {exc}") from exc

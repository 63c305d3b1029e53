"""Independent episode jobs of a suite, with deterministic per-episode seeds.

Episode ``i`` of every cell uses seed ``suite.seed + i``: all methods and policies of a task and
perturbation meet the same scenes and the same sampler seeds (common random numbers), and one
cell reproduces exactly with ``vls run --seed SEED --episodes N`` and the same overrides.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import asdict, dataclass

from vls.evaluation.suite import SuiteConfig

CELL_FIELDS = ("task", "instruction", "perturbation", "method", "policy")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "x"


@dataclass(frozen=True)
class EpisodeJob:
    """One episode of one cell; a plain value that crosses process and Ray boundaries."""

    task: str
    instruction: str
    perturbation: str
    method: str
    policy: str
    episode: int  # index within the cell, 0..episodes-1
    seed: int  # scene and sampler seed of this episode
    overrides: tuple[str, ...] = ()  # run-config overrides, `a.b=value`
    save_outputs: bool = False  # write recording/video/transcript into the episode folder

    @property
    def cell(self) -> tuple[str, str, str, str, str]:
        return (self.task, self.instruction, self.perturbation, self.method, self.policy)

    @property
    def cell_id(self) -> str:
        """Filesystem-safe, stable name of the cell (the instruction enters as a short hash)."""
        h = hashlib.sha1(self.instruction.encode()).hexdigest()[:8]
        return "__".join(_slug(s) for s in (self.task, self.perturbation, self.method, self.policy)) + f"__{h}"

    @property
    def key(self) -> str:
        return f"{self.cell_id}/{self.episode:04d}"

    def to_dict(self) -> dict:
        d = asdict(self)
        d["overrides"] = list(self.overrides)
        return d


def make_jobs(suite: SuiteConfig) -> list[EpisodeJob]:
    """All jobs of the suite, in grid order (task, instruction, perturbation, method, policy, episode)."""
    jobs = []
    for t in suite.tasks:
        for instruction in t.instructions:
            for perturbation in suite.perturbations:
                for method in suite.methods:
                    for policy in suite.policies:
                        for i in range(suite.episodes):
                            jobs.append(EpisodeJob(
                                task=t.task, instruction=instruction, perturbation=perturbation,
                                method=method, policy=policy, episode=i, seed=suite.seed + i,
                                overrides=tuple(suite.overrides), save_outputs=suite.save_episodes,
                            ))
    return jobs

"""Scripted-expert demonstrations on LIBERO tasks, in the project's demo HDF5 layout.

Recording and writing reuse ``sim.demos`` (``record_demo``, ``write_demos``): the file has the
tabletop's layout (``data/demo_<k>/obs/{qpos, gripper, ee_pos, objects, object_mask}``,
``actions``, ``states``, ``dones``) with LIBERO's 7-D OSC actions ``(N, 7)`` and MuJoCo
``qpos``+``qvel`` states. After writing, each demo's ``task`` attr is its own task name
(``libero_spatial/3``), ``init_state`` names the official init state, and ``env_args`` says
``"type": "libero"``. Demo seeds are init-state indices: demo i of a task starts from official
init state ``seed + i`` (mod 50).
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

logger = logging.getLogger(__name__)


@dataclass
class LiberoDemoConfig:
    """What to record: ``tasks`` (LIBERO task names), ``episodes`` per task from init states
    ``seed`` .. ``seed + episodes - 1``; ``targets``: "goal" (the BDDL goal's bowl) or "random"
    (play data: any bowl of the scene, seeded per episode). ``task`` / ``perturbation`` /
    ``action_noise`` are what ``sim.demos.write_demos`` records in the file's attributes."""

    tasks: list[str] = field(default_factory=lambda: [f"libero_spatial/{i}" for i in range(10)])
    episodes: int = 10
    seed: int = 0
    targets: str = "goal"
    perturbation: str = "none"
    action_noise: float = 0.0

    def __post_init__(self) -> None:
        from sim.libero import parse_task

        for t in self.tasks:
            parse_task(t, self.perturbation)
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if self.targets not in ("goal", "random"):
            raise ValueError(f"targets must be 'goal' or 'random', got {self.targets!r}")

    @property
    def task(self) -> str:
        suites = sorted({t.split("/")[0] for t in self.tasks})
        return suites[0] if len(suites) == 1 else ",".join(suites)


def record_task(task: str, cfg: LiberoDemoConfig, expert_config=None) -> list:
    """Expert episodes of one task -> ``sim.demos.Demo`` list (each tagged ``.task``)."""
    from sim.demos import record_demo
    from sim.libero import factory, parse_task

    world = factory(task, cfg.perturbation, cfg.seed)
    if parse_task(task, cfg.perturbation)[0].startswith("libero_goal"):
        from sim.libero.goal_expert import GoalExpert as Expert
    else:
        from sim.libero.expert import LiberoExpert as Expert
    expert = Expert(world, expert_config)
    demos = []
    try:
        for i in range(cfg.episodes):
            seed = cfg.seed + i
            targets = "random" if cfg.targets == "random" else "goal"
            d = record_demo(world, expert, seed, targets)
            d.task = task
            d.init_state = int(world.init_index)
            if not d.success:
                logger.info("%s init %d failed: %s", task, d.init_state, d.failure)
            demos.append(d)
    finally:
        world.close()
    return demos


def write_libero_demos(path: str | Path, demos: list, cfg: LiberoDemoConfig) -> int:
    """``sim.demos.write_demos`` + the LIBERO attributes (see the module docstring)."""
    from sim.demos import write_demos

    n = write_demos(path, demos, cfg)
    good = [d for d in demos if d.success]
    with h5py.File(path, "r+") as f:
        data = f["data"]
        env_args = json.loads(data.attrs["env_args"])
        env_args.update({"type": "libero", "env_name": cfg.task,
                         "env_kwargs": {"tasks": list(cfg.tasks), "perturbation": cfg.perturbation,
                                        "control_dt": good[0].control_dt if good else 0.05}})
        data.attrs["env_args"] = json.dumps(env_args)
        data.attrs["tasks"] = json.dumps(list(cfg.tasks))
        for k, d in enumerate(good):
            g = data[f"demo_{k}"]
            g.attrs["task"] = d.task
            g.attrs["init_state"] = d.init_state
    return n


def summarize(demos: list, cfg: LiberoDemoConfig, elapsed_s: float | None = None) -> dict:
    """Per-task success counts and one row per episode."""
    per_task: dict[str, dict] = {}
    for d in demos:
        row = per_task.setdefault(d.task, {"n": 0, "success": 0, "failures": []})
        row["n"] += 1
        row["success"] += int(d.success)
        if not d.success:
            row["failures"].append({"init_state": d.init_state, "failure": d.failure})
    for row in per_task.values():
        row["success_rate"] = row["success"] / row["n"]
    steps = [d.steps for d in demos if d.success]
    return {
        "success_rate": float(np.mean([d.success for d in demos])) if demos else 0.0,
        "n_demos": len(demos), "n_success": int(sum(d.success for d in demos)),
        "per_task": per_task,
        "steps_mean": float(np.mean(steps)) if steps else 0.0,
        "steps_max": int(max(steps)) if steps else 0,
        "elapsed_s": elapsed_s,
        "config": {"tasks": list(cfg.tasks), "episodes": cfg.episodes, "seed": cfg.seed,
                   "targets": cfg.targets, "perturbation": cfg.perturbation},
        "demos": [dict(d.summary(), task=d.task, init_state=d.init_state) for d in demos],
    }


def run(cfg: LiberoDemoConfig, out: str | Path) -> dict:
    """Record every task of ``cfg``, write ``demos.hdf5`` and ``summary.json`` under ``out``."""
    from sim.demos import write_summary

    out = Path(out)
    t0 = time.perf_counter()
    demos: list = []
    for task in cfg.tasks:
        t1 = time.perf_counter()
        got = record_task(task, cfg)
        demos.extend(got)
        logger.info("%s: %d/%d in %.0f s", task, sum(d.success for d in got), len(got),
                    time.perf_counter() - t1)
        # keep what is done so far on disk: long runs can be cut off
        write_libero_demos(out / "demos.hdf5", demos, cfg)
        write_summary(out / "summary.json", summarize(demos, cfg, time.perf_counter() - t0))
    return summarize(demos, cfg, time.perf_counter() - t0)


def merge_demo_files(paths: list[str | Path], out: str | Path) -> int:
    """Concatenate demo files of this layout into ``out`` (demos renumbered in order; the data
    attrs of the first file, with ``total``, ``n_demos`` and ``tasks`` recomputed). Returns the
    number of demos."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.tmp")
    k, total, tasks = 0, 0, []
    with h5py.File(tmp, "w") as dst:
        data = dst.create_group("data")
        for i, p in enumerate(paths):
            with h5py.File(p, "r") as src:
                if i == 0:
                    data.attrs.update(dict(src["data"].attrs))
                tasks += json.loads(src["data"].attrs.get("tasks", "[]"))
                names = sorted(src["data"].keys(), key=lambda s: int(s.split("_")[-1]))
                for name in names:
                    src.copy(src["data"][name], data, name=f"demo_{k}")
                    total += int(src["data"][name].attrs["num_samples"])
                    k += 1
        data.attrs["total"] = total
        data.attrs["n_demos"] = k
        data.attrs["tasks"] = json.dumps(tasks)
        env_args = json.loads(data.attrs["env_args"])
        env_args.setdefault("env_kwargs", {})["tasks"] = tasks
        data.attrs["env_args"] = json.dumps(env_args)
    tmp.replace(out)
    return k

"""Play-data demonstrations: record scripted-expert episodes, write and read robomimic-style HDF5.

Each demo resets the env with ``seed + i`` and (for play data) ``targets="random"``, so the
expert's target cube (and plate) is drawn uniformly per demo and the data is multimodal. Only
successful demos go into ``demos.hdf5``; every demo, failed or not, is listed in
``summary.json``.

HDF5 layout (robomimic-style; step t pairs the observation before action t with action t)::

    data/                       attrs: total (steps over all demos), n_demos, env_args (JSON),
                                       task, perturbation, seed, control_dt, obs_keys (JSON)
    data/demo_<k>/              attrs: num_samples, task, perturbation, seed, target, plate,
                                       targets (JSON), instruction, control_dt, success
    data/demo_<k>/obs/<key>     (N, ...) float32 for each observation key (qpos (N,7),
                                       gripper (N,1), ee_pos (N,3), objects (N,6,4),
                                       object_mask (N,6))
    data/demo_<k>/actions       (N, 8) float32: 7 joint-position targets [rad] + gripper (1 open)
    data/demo_<k>/states        (N, nq + nv) float64 MuJoCo qpos and qvel before each action
                                       (gzip; nq differs between scenes with distractors)
    data/demo_<k>/dones         (N,) uint8, 1 on the last step

Files are written to a temporary name in the same folder and renamed into place.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

import h5py
import numpy as np

from sim.expert import ExpertConfig, ScriptedExpert

logger = logging.getLogger(__name__)

OBS_KEYS = ("qpos", "gripper", "ee_pos", "objects", "object_mask")
ACTION_DIM = 8
FORMAT_VERSION = 1


@dataclass
class DemoConfig:
    """What to record.

    task / perturbation: registered names (see ``sim.TASKS`` / ``sim.PERTURBATIONS``).
    episodes: number of demos; demo i uses env seed ``seed + i``.
    targets: "random" (play data: uniform per role per demo) or a target name ("red cube").
    max_steps: cap on control steps per demo; 0 takes the task's horizon.
    action_noise: std [rad] of Gaussian noise added to the executed joint targets in free-space
        phases (DART, Laskey et al. 2017; ``ScriptedExpert.in_transit``): the expert's plan
        continues from the perturbed command, so the recorded (clean) actions show how to
        recover from small errors, the kind a learned policy makes. Contact and precise phases
        stay noise-free so every demo still succeeds. 0 records the nominal trajectories.
    """

    task: str = "touch_cube"
    perturbation: str = "none"
    episodes: int = 10
    seed: int = 0
    targets: str = "random"
    max_steps: int = 0
    action_noise: float = 0.0
    expert: ExpertConfig = field(default_factory=ExpertConfig)

    def __post_init__(self) -> None:
        from sim import PERTURBATIONS, TASKS

        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose from {sorted(TASKS)}")
        if self.perturbation not in PERTURBATIONS:
            raise ValueError(f"unknown perturbation {self.perturbation!r}; choose from "
                             f"{sorted(PERTURBATIONS)}")
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if self.max_steps < 0:
            raise ValueError(f"max_steps must be >= 0 (0 = task horizon), got {self.max_steps}")
        if not self.targets:
            raise ValueError('targets must be "random" or an object name such as "red cube"')
        if not 0.0 <= self.action_noise <= 0.1:
            raise ValueError(f"action_noise must be in [0, 0.1] rad, got {self.action_noise}")


@dataclass
class Demo:
    """One recorded episode. obs[key]: (N, ...); actions (N, 8); states (N, nq + nv)."""

    seed: int
    targets: dict[str, str]
    instruction: str
    obs: dict[str, np.ndarray]
    actions: np.ndarray
    states: np.ndarray
    success: bool
    outcome: dict
    failure: str | None = None
    seconds: float = 0.0
    control_dt: float = 0.1

    @property
    def steps(self) -> int:
        return int(len(self.actions))

    @property
    def target(self) -> str:
        return next(iter(self.targets.values()))

    def summary(self) -> dict:
        return {"seed": self.seed, "target": self.target, "targets": dict(self.targets),
                "success": bool(self.success), "steps": self.steps, "outcome": self.outcome,
                "failure": self.failure}


def record_demo(env, expert: ScriptedExpert, seed: int, targets: str | dict = "random",
                max_steps: int = 0, action_noise: float = 0.0) -> Demo:
    """Reset ``env`` with ``seed`` and ``targets``, run the expert to its end and record it.

    action_noise: see ``DemoConfig``; the noise generator is seeded with ``seed``.
    """
    t0 = time.perf_counter()
    obs = env.reset(seed=seed, targets=targets)
    expert.reset()
    rng = np.random.default_rng(seed)
    horizon = max_steps or env.task.horizon
    frames: dict[str, list[np.ndarray]] = {k: [] for k in OBS_KEYS}
    actions, states = [], []
    while not expert.done and len(actions) < horizon:
        action = expert.act()
        for k in OBS_KEYS:
            frames[k].append(obs[k])
        states.append(np.concatenate([env.data.qpos, env.data.qvel]))
        actions.append(action)
        executed = action
        if action_noise > 0 and expert.in_transit:
            # env.step clips to the joint limits and the expert's IK step clips its command
            executed = action.copy()
            executed[:7] += rng.normal(0.0, action_noise, 7)
            expert.q_cmd = executed[:7].copy()
        obs = env.step(executed)
        expert.observe()
    failure = expert.failed
    if failure is None and not expert.done:
        failure = f"horizon of {horizon} steps reached in phase {expert.phase!r}"
    success = env.success()
    if not success and failure is None:
        failure = f"script finished but the task is not done (outcome {env.outcome()})"
    return Demo(
        seed=int(seed), targets=dict(env.task.targets), instruction=env.task.instruction,
        obs={k: np.stack(v).astype(np.float32) for k, v in frames.items()},
        actions=np.stack(actions).astype(np.float32), states=np.stack(states),
        success=bool(success), outcome=env.outcome(), failure=None if success else failure,
        seconds=time.perf_counter() - t0, control_dt=float(env.control_dt),
    )


def iter_demos(cfg: DemoConfig) -> Iterator[Demo]:
    """Yield ``cfg.episodes`` demos (seeds ``cfg.seed`` ..), successful or not."""
    from sim import make_env

    env = make_env(cfg.task, perturbation=cfg.perturbation, seed=cfg.seed)
    expert = ScriptedExpert(env, cfg.expert)
    try:
        for i in range(cfg.episodes):
            demo = record_demo(env, expert, cfg.seed + i, cfg.targets, cfg.max_steps, cfg.action_noise)
            if not demo.success:
                logger.info("demo seed %d (%s) failed: %s", demo.seed, demo.targets, demo.failure)
            yield demo
    finally:
        env.close()


def _atomic_path(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def write_demos(path: str | Path, demos: list[Demo], cfg: DemoConfig) -> int:
    """Write the successful demos of ``demos`` to ``path`` (HDF5, atomically). Returns how many."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    good = [d for d in demos if d.success]
    control_dt = good[0].control_dt if good else 0.1
    env_args = {"env_name": cfg.task, "type": "vls_tabletop",
                "env_kwargs": {"task": cfg.task, "perturbation": cfg.perturbation,
                               "control_dt": control_dt}}
    tmp = _atomic_path(path)
    try:
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            data.attrs.update({
                "total": int(sum(d.steps for d in good)), "n_demos": len(good),
                "env_args": json.dumps(env_args), "task": cfg.task,
                "perturbation": cfg.perturbation, "seed": cfg.seed, "control_dt": control_dt,
                "action_noise": cfg.action_noise,
                "obs_keys": json.dumps(list(OBS_KEYS)), "format_version": FORMAT_VERSION,
            })
            for k, d in enumerate(good):
                g = data.create_group(f"demo_{k}")
                g.attrs.update({
                    "num_samples": d.steps, "task": cfg.task, "perturbation": cfg.perturbation,
                    "seed": d.seed, "target": d.targets.get("cube", d.target),
                    "plate": d.targets.get("plate", ""), "targets": json.dumps(d.targets),
                    "instruction": d.instruction, "control_dt": control_dt,
                    "success": bool(d.success),
                })
                obs = g.create_group("obs")
                for key in OBS_KEYS:
                    obs.create_dataset(key, data=d.obs[key])
                g.create_dataset("actions", data=d.actions)
                g.create_dataset("states", data=d.states, compression="gzip", compression_opts=4)
                dones = np.zeros(d.steps, dtype=np.uint8)
                dones[-1] = 1
                g.create_dataset("dones", data=dones)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return len(good)


def summarize(demos: list[Demo], cfg: DemoConfig, elapsed_s: float | None = None) -> dict:
    """summary.json content: success rate, per-target counts, steps, one row per demo."""
    n = len(demos)
    per_target: dict[str, dict[str, int]] = {}
    for d in demos:
        key = " -> ".join(d.targets.values())
        row = per_target.setdefault(key, {"n": 0, "success": 0})
        row["n"] += 1
        row["success"] += int(d.success)
    steps = [d.steps for d in demos if d.success]
    return {
        "success_rate": sum(d.success for d in demos) / n if n else 0.0,
        "n_demos": n,
        "n_success": int(sum(d.success for d in demos)),
        "task": cfg.task, "perturbation": cfg.perturbation, "seed": cfg.seed,
        "per_target": dict(sorted(per_target.items())),
        "steps_mean": float(np.mean(steps)) if steps else 0.0,
        "steps_max": int(max(steps)) if steps else 0,
        "elapsed_s": elapsed_s,
        "config": asdict(cfg),
        "demos": [d.summary() for d in demos],
    }


def write_summary(path: str | Path, summary: dict) -> None:
    """Write ``summary`` as JSON atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _atomic_path(path)
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, path)


def load_demos(path: str | Path) -> tuple[dict, list[dict]]:
    """Read ``demos.hdf5`` -> (data attrs, demos in index order).

    Each demo is ``{"name", "attrs", "obs": {key: (N, ...)}, "actions": (N, 8),
    "states": (N, nq + nv), "dones": (N,)}``; JSON attrs (env_args, targets, obs_keys) are
    decoded.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no demo file {path}; create one with `vls demos --out DIR`")
    with h5py.File(path, "r") as f:
        if "data" not in f:
            raise ValueError(f"{path} has no 'data' group; is it a demos.hdf5 from `vls demos`?")
        meta = _attrs(f["data"])
        names = sorted(f["data"].keys(), key=lambda s: int(s.split("_")[-1]))
        demos = []
        for name in names:
            g = f["data"][name]
            demos.append({
                "name": name, "attrs": _attrs(g),
                "obs": {k: g["obs"][k][()] for k in g["obs"]},
                "actions": g["actions"][()], "states": g["states"][()], "dones": g["dones"][()],
            })
    return meta, demos


def _attrs(node) -> dict:
    out = {}
    for k, v in node.attrs.items():
        if isinstance(v, np.generic):
            v = v.item()
        if k in ("env_args", "targets", "obs_keys") and isinstance(v, str):
            v = json.loads(v)
        out[k] = v
    return out

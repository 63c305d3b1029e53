"""Training loop for the base policies: seeded, resumable, EMA weights, loss curve.

``train_policy(cfg, data, out_dir, seed=...)`` fits the normalizer on the demo windows, then runs
AdamW with linear warm-up and cosine decay. Every ``save_every`` steps and at the end it writes

* the checkpoint (``vls.policies.checkpoint``; EMA weights when ``train.ema``),
* ``train_state.pt``: raw weights, EMA weights, optimizer state, step, generator state and the
  loss history, saved with ``torch.save`` of tensors and plain values only (loaded back with
  ``weights_only=True``),
* ``training_curve.png`` and ``train_config.yaml``.

Calling it again on the same folder resumes from ``train_state.pt``: same seed, data and config
give the same weights as an uninterrupted run.
"""

from __future__ import annotations

import logging
import math
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from vls.config import save_config, to_dict
from vls.cpu_clock import CpuClock
from vls.policies.checkpoint import git_commit, save_checkpoint
from vls.policies.config import PolicyConfig
from vls.policies.dataset import file_sha256, load_windows
from vls.policies.model import ChunkPolicy, make_policy

logger = logging.getLogger(__name__)

STATE_FILE = "train_state.pt"
CURVE_FILE = "training_curve.png"


@dataclass
class TrainConfig:
    """Optimization options.

    steps: optimizer steps in total (a resumed run continues up to this number).
    batch_size: windows per step. lr: peak learning rate; warmup_steps: linear ramp from 0;
    afterwards cosine decay to ``lr * final_lr_ratio``. weight_decay: AdamW decoupled decay.
    grad_clip: max gradient norm (None = off). ema: keep an exponential moving average of the
    weights and save it as the checkpoint; ema_decay: its asymptotic decay (warmed up as in
    Diffusion Policy, ``min(ema_decay, (1 + n) / (10 + n))``).
    save_every: steps between checkpoints; log_every: steps between loss-history entries.
    max_demos: use only the first N demos (None = all). num_threads: torch CPU threads.
    proprio_noise: std [rad] of Gaussian noise added to the observed joint positions of each
    window (the end-effector position is recomputed by forward kinematics of the arm, the action
    labels stay as recorded). Scripted demos follow thin, noise-free paths; with the labels
    being absolute joint targets, a perturbed start state paired with the nominal targets
    teaches the policy to steer back onto the path, as DART-style noise injection would.
    0 disables it (and needs no robot model).
    """

    steps: int = 6000
    batch_size: int = 128
    lr: float = 3e-3
    warmup_steps: int = 200
    final_lr_ratio: float = 0.05
    weight_decay: float = 1e-6
    grad_clip: float | None = 1.0
    ema: bool = True
    ema_decay: float = 0.995
    save_every: int = 1000
    log_every: int = 25
    max_demos: int | None = None
    num_threads: int = 1
    proprio_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("steps", "batch_size", "save_every", "log_every", "num_threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"train.{name} must be >= 1, got {getattr(self, name)}")
        if self.lr <= 0:
            raise ValueError(f"train.lr must be positive, got {self.lr}")
        if self.warmup_steps < 0:
            raise ValueError(f"train.warmup_steps must be >= 0, got {self.warmup_steps}")
        if not 0 <= self.final_lr_ratio <= 1:
            raise ValueError(f"train.final_lr_ratio must be in [0, 1], got {self.final_lr_ratio}")
        if not 0 <= self.ema_decay < 1:
            raise ValueError(f"train.ema_decay must be in [0, 1), got {self.ema_decay}")
        if self.grad_clip is not None and self.grad_clip <= 0:
            raise ValueError(f"train.grad_clip must be positive or null, got {self.grad_clip}")
        if self.proprio_noise < 0:
            raise ValueError(f"train.proprio_noise must be >= 0, got {self.proprio_noise}")
        if self.max_demos is not None and self.max_demos < 1:
            raise ValueError(f"train.max_demos must be >= 1 or null, got {self.max_demos}")


@dataclass
class TrainRunConfig:
    """What ``vls train`` resolves: the policy architecture and the optimization options."""

    policy: PolicyConfig = field(default_factory=PolicyConfig)
    train: TrainConfig = field(default_factory=TrainConfig)


@dataclass
class TrainResult:
    out_dir: Path
    steps: int
    final_loss: float
    wall_time_s: float
    resumed_from: int
    cpu_time_s: float
    cpu_steal_share: float | None


def lr_at(step: int, cfg: TrainConfig) -> float:
    """Learning rate for optimizer step ``step`` (0-based)."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    span = max(cfg.steps - cfg.warmup_steps, 1)
    progress = min((step - cfg.warmup_steps) / span, 1.0)
    low = cfg.lr * cfg.final_lr_ratio
    return low + 0.5 * (cfg.lr - low) * (1 + math.cos(math.pi * progress))


class ProprioNoise:
    """Perturb ``qpos`` by N(0, std²) within the joint limits and recompute ``ee_pos`` by FK."""

    def __init__(self, std: float, device: str | torch.device) -> None:
        from sim import robot
        from vls.policies.adapters import JointToEETrajectory

        self.std = std
        self.fk = JointToEETrajectory(device)
        limits = torch.tensor(np.array(robot.JOINT_LIMITS), dtype=torch.float32, device=device)
        self.low, self.high = limits[:, 0], limits[:, 1]

    @torch.no_grad()
    def __call__(self, obs: dict[str, torch.Tensor], generator: torch.Generator) -> dict[str, torch.Tensor]:
        q = obs["qpos"]
        noisy = q + self.std * torch.randn(q.shape, generator=generator, device=q.device)
        noisy = torch.maximum(torch.minimum(noisy, self.high), self.low)
        ee = self.fk(noisy[:, None, :])[:, 0]
        return dict(obs, qpos=noisy, ee_pos=ee)


class EMA:
    """Exponential moving average of a module's floating-point parameters and buffers."""

    def __init__(self, model: torch.nn.Module, decay: float) -> None:
        self.decay = decay
        self.updates = 0
        self.shadow = {k: v.detach().clone() for k, v in model.state_dict().items()}
        self._pairs = None

    def load(self, shadow: dict[str, torch.Tensor], updates: int) -> None:
        """Restore a saved average (resuming a run)."""
        self.shadow = shadow
        self.updates = updates
        self._pairs = None

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        self.updates += 1
        d = min(self.decay, (1 + self.updates) / (10 + self.updates))
        if self._pairs is None or self._pairs[0] is not model:
            state = model.state_dict()  # tensors share storage with the live parameters
            floats = [k for k, v in state.items() if v.dtype.is_floating_point]
            others = [k for k in state if k not in floats]
            self._pairs = (model, [self.shadow[k] for k in floats], [state[k] for k in floats],
                           [(self.shadow[k], state[k]) for k in others])
        _, dst, src, others = self._pairs
        torch._foreach_lerp_(dst, src, 1 - d)
        for a, b in others:
            a.copy_(b)


def plot_curve(steps: list[int], losses: list[float], path: Path, title: str) -> None:
    """Training loss vs step (log scale) with a moving average, written with matplotlib Agg."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    ax.plot(steps, losses, lw=0.8, alpha=0.4, label="loss")
    if len(losses) >= 5:
        w = max(len(losses) // 20, 2)
        avg = [sum(losses[max(0, i - w + 1): i + 1]) / len(losses[max(0, i - w + 1): i + 1])
               for i in range(len(losses))]
        ax.plot(steps, avg, lw=1.5, label=f"moving average ({w})")
    ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _seeded_policy(cfg: PolicyConfig, seed: int, device: str | torch.device) -> ChunkPolicy:
    torch.manual_seed(seed)
    return make_policy(cfg, device)


def train_policy(
    cfg: TrainRunConfig, data: str | Path, out_dir: str | Path, *, seed: int = 0,
    device: str | torch.device = "cpu", resume: bool = True,
    progress: Callable[[int, float], None] | None = None,
) -> TrainResult:
    """Train ``cfg.policy`` on the demo file ``data`` into ``out_dir``; see the module docstring.

    ``progress(step, loss)`` is called after every optimizer step (the CLI drives tqdm with it).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tc = cfg.train
    threads = torch.get_num_threads()
    torch.set_num_threads(tc.num_threads)
    try:
        return _train(cfg, data, out, seed=seed, device=device, resume=resume, progress=progress)
    finally:
        torch.set_num_threads(threads)


def _train(cfg: TrainRunConfig, data, out: Path, *, seed, device, resume, progress) -> TrainResult:
    tc = cfg.train
    windows = load_windows(data, cfg.policy, tc.max_demos)
    data_hash = file_sha256(data)
    policy = _seeded_policy(cfg.policy, seed, device)
    proprio = torch.cat([windows.obs[k] for k in ("qpos", "gripper", "ee_pos")], dim=-1)
    policy.normalizer.fit(windows.actions, proprio, windows.obs["objects"], windows.obs["object_mask"])
    policy.to(device)

    decay, no_decay = [], []
    for name, p in policy.named_parameters():
        (no_decay if p.dim() < 2 or "norm" in name else decay).append(p)
    optimizer = torch.optim.AdamW(
        [{"params": decay, "weight_decay": tc.weight_decay}, {"params": no_decay, "weight_decay": 0.0}],
        lr=tc.lr, betas=(0.9, 0.999), fused=torch.device(device).type in ("cpu", "cuda"),
    )
    generator = torch.Generator(device=device).manual_seed(seed)
    ema = EMA(policy, tc.ema_decay) if tc.ema else None
    perturb = ProprioNoise(tc.proprio_noise, device) if tc.proprio_noise > 0 else None
    history_steps: list[int] = []
    history_loss: list[float] = []
    start, prior_wall, prior_cpu = 0, 0.0, 0.0

    state_file = out / STATE_FILE
    if resume and state_file.exists():
        state = torch.load(state_file, map_location=device, weights_only=True)
        if state.get("config") != _config_signature(cfg) or state.get("data_sha256") != data_hash:
            raise ValueError(
                f"{state_file} was written by a run with another config or data file; "
                "use a fresh --out folder or delete that file to start over"
            )
        policy.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        generator.set_state(state["generator"].cpu() if device == "cpu" else state["generator"])
        if ema is not None and "ema" in state:
            ema.load({k: v.to(device) for k, v in state["ema"].items()}, int(state["ema_updates"]))
        history_steps = [int(s) for s in state["history_steps"].tolist()]
        history_loss = [float(v) for v in state["history_loss"].tolist()]
        start = int(state["step"])
        prior_wall = float(state.get("wall_time_s", 0.0))
        prior_cpu = float(state.get("cpu_time_s", 0.0))
        logger.info("resuming %s from step %d", out, start)
    resumed_from = start
    if start >= tc.steps:
        logger.info("%s already trained for %d >= %d steps; nothing to do", out, start, tc.steps)

    def save(step: int) -> None:
        span = clock.elapsed()
        wall, cpu = prior_wall + span.wall_s, prior_cpu + span.cpu_s
        final_loss = history_loss[-1] if history_loss else float("nan")
        provenance = {
            "data": str(data), "data_sha256": data_hash, "data_attrs": windows.attrs,
            "num_demos": windows.num_demos, "num_windows": len(windows),
            "config": to_dict(cfg), "seed": seed, "git_commit": git_commit(),
            "training_steps": step, "final_loss": final_loss, "wall_time_s": round(wall, 1),
            "cpu_time_s": round(cpu, 1), "cpu_steal_share_since_resume": span.steal_share,
            "ema": tc.ema, "torch": torch.__version__, "python": platform.python_version(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "num_parameters": sum(p.numel() for p in policy.parameters()),
        }
        save_checkpoint(policy, out, provenance, state_dict=ema.shadow if ema else None)
        state = {
            "step": step, "model": policy.state_dict(), "optimizer": optimizer.state_dict(),
            "generator": generator.get_state(), "config": _config_signature(cfg),
            "data_sha256": data_hash, "wall_time_s": wall, "cpu_time_s": cpu,
            "history_steps": torch.tensor(history_steps, dtype=torch.long),
            "history_loss": torch.tensor(history_loss, dtype=torch.float64),
        }
        if ema is not None:
            state["ema"] = ema.shadow
            state["ema_updates"] = ema.updates
        tmp = state_file.with_name(STATE_FILE + ".tmp")
        torch.save(state, tmp)
        tmp.replace(state_file)
        save_config(cfg, out / "train_config.yaml")
        if history_steps:
            plot_curve(history_steps, history_loss, out / CURVE_FILE,
                       f"{cfg.policy.kind} on {Path(data).parent.name}/{Path(data).name} (seed {seed})")

    policy.train()
    clock = CpuClock()
    N = len(windows)
    running, count = 0.0, 0
    loss_value = float("nan")
    for step in range(start, tc.steps):
        for group in optimizer.param_groups:
            group["lr"] = lr_at(step, tc)
        idx = torch.randint(N, (tc.batch_size,), generator=generator, device=device).cpu()
        obs, actions = windows.batch(idx)
        obs = {k: v.to(device) for k, v in obs.items()}
        if perturb is not None:
            obs = perturb(obs, generator)
        cond = policy.encode(obs)
        loss = policy.loss(policy.normalize(actions.to(device)), cond, generator)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if tc.grad_clip is not None:
            torch.nn.utils.clip_grad_norm_(policy.parameters(), tc.grad_clip)
        optimizer.step()
        if ema is not None:
            ema.update(policy)
        loss_value = float(loss.detach())
        running += loss_value
        count += 1
        if (step + 1) % tc.log_every == 0 or step + 1 == tc.steps:
            history_steps.append(step + 1)
            history_loss.append(running / count)
            running, count = 0.0, 0
        if progress is not None:
            progress(step + 1, loss_value)
        if (step + 1) % tc.save_every == 0 or step + 1 == tc.steps:
            save(step + 1)
    if start >= tc.steps and not (out / "model.safetensors").exists():
        save(start)
    span = clock.elapsed()
    policy.eval()
    final = history_loss[-1] if history_loss else loss_value
    return TrainResult(out, max(start, tc.steps), final, prior_wall + span.wall_s, resumed_from,
                       prior_cpu + span.cpu_s, span.steal_share)


def _config_signature(cfg: TrainRunConfig) -> str:
    """Config fields that must agree for a resume (everything but the total step count)."""
    import json

    d = to_dict(cfg)
    d["train"] = {k: v for k, v in d["train"].items() if k not in ("steps", "save_every", "log_every")}
    return json.dumps(d, sort_keys=True)

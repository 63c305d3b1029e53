"""``PolicyConfig``: everything that fixes a base policy's architecture, shapes and sampler defaults.

It is saved as ``config.json`` beside the weights of every checkpoint and is enough to rebuild
the network before loading them. Training options live in ``vls.policies.training.TrainConfig``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

# Observation layout of the task world (docs/INTERFACES.md).
OBS_KEYS = ("qpos", "gripper", "ee_pos", "objects", "object_mask")
PROPRIO_KEYS = ("qpos", "gripper", "ee_pos")


@dataclass
class PolicyConfig:
    """Architecture and sampling defaults of one frozen base policy.

    kind: "diffusion" (ε-prediction, DDPM training, DDIM/DDPM sampling) or "flow" (rectified flow).
    horizon: T, length of an action chunk; n_action_steps: how many of its first actions run.
    action_dim: D (7 joint-position targets + 1 gripper command).
    qpos_dim, gripper_dim, ee_dim: proprioception sizes; max_objects, object_dim: object slots.
    num_kinds: object categories in the slot's last column (0 cube, 1 plate, 2 other).
    down_dims, kernel_size, n_groups, time_embed_dim: temporal U-Net (``vls.policies.unet``).
    activation: "mish" (Diffusion Policy's choice) or "silu" (same role, cheaper on CPU), in the
    U-Net and the observation encoder.
    obs_hidden, cond_dim: observation encoder width and size of its global output.
    token_dim: per-object tokens the U-Net's bottleneck attends to (0 = global vector only).
    num_train_steps: K of the DDPM schedule (diffusion only).
    num_inference_steps: default denoising steps for ``sample``.
    eta: DDIM stochasticity for diffusion sampling (0 deterministic DDIM, 1 DDPM-like).
    flow_noise: share of re-drawn noise per step in the stochastic flow sampler (0 = Euler).
    clip_sample: bound on the clean-action estimate during diffusion sampling (None = off).
    flow_time_scale: flow time t in [0, 1] is multiplied by this before the time embedding.
    """

    kind: Literal["diffusion", "flow"] = "diffusion"
    horizon: int = 16
    n_action_steps: int = 8
    action_dim: int = 8
    qpos_dim: int = 7
    gripper_dim: int = 1
    ee_dim: int = 3
    max_objects: int = 6
    object_dim: int = 4
    num_kinds: int = 3
    down_dims: list[int] = field(default_factory=lambda: [32, 64, 128])
    kernel_size: int = 5
    n_groups: int = 8
    time_embed_dim: int = 64
    activation: Literal["mish", "silu"] = "mish"
    obs_hidden: int = 128
    cond_dim: int = 128
    token_dim: int = 64
    num_train_steps: int = 100
    num_inference_steps: int = 10
    eta: float = 0.0
    flow_noise: float = 0.0
    clip_sample: float | None = 1.0
    flow_time_scale: float = 100.0

    def __post_init__(self) -> None:
        from vls.policies.model import policy_class  # the registry of policy kinds

        policy_class(self.kind)
        for name in ("horizon", "action_dim", "qpos_dim", "gripper_dim", "ee_dim", "max_objects",
                     "num_kinds", "kernel_size", "n_groups", "time_embed_dim", "obs_hidden",
                     "cond_dim", "num_train_steps", "num_inference_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not 1 <= self.n_action_steps <= self.horizon:
            raise ValueError(
                f"n_action_steps must be in [1, horizon={self.horizon}], got {self.n_action_steps}"
            )
        if self.object_dim != 4:
            raise ValueError(f"object_dim must be 4 ([x, y, z, kind]), got {self.object_dim}")
        if not self.down_dims:
            raise ValueError("down_dims must list at least one U-Net level")
        factor = 2 ** (len(self.down_dims) - 1)
        if self.horizon % factor:
            raise ValueError(
                f"horizon={self.horizon} must be divisible by {factor} for {len(self.down_dims)} "
                "U-Net levels; change horizon or down_dims"
            )
        bad = [c for c in self.down_dims if c % self.n_groups]
        if bad:
            raise ValueError(f"down_dims {bad} are not divisible by n_groups={self.n_groups}")
        if self.kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd, got {self.kernel_size}")
        if self.activation not in ("mish", "silu"):
            raise ValueError(f"activation must be 'mish' or 'silu', got {self.activation!r}")
        if self.token_dim < 0:
            raise ValueError(f"token_dim must be >= 0, got {self.token_dim}")
        if self.time_embed_dim % 2:
            raise ValueError(f"time_embed_dim must be even, got {self.time_embed_dim}")
        if self.kind == "diffusion" and self.num_inference_steps > self.num_train_steps:
            raise ValueError(
                f"num_inference_steps={self.num_inference_steps} exceeds num_train_steps="
                f"{self.num_train_steps}"
            )
        if not 0.0 <= self.eta <= 1.0:
            raise ValueError(f"eta must be in [0, 1], got {self.eta}")
        if not 0.0 <= self.flow_noise <= 1.0:
            raise ValueError(f"flow_noise must be in [0, 1], got {self.flow_noise}")
        if self.clip_sample is not None and self.clip_sample <= 0:
            raise ValueError(f"clip_sample must be positive or null, got {self.clip_sample}")
        if self.flow_time_scale <= 0:
            raise ValueError(f"flow_time_scale must be positive, got {self.flow_time_scale}")

    @property
    def encoding_dim(self) -> int:
        """Size C of ``encode``'s output: global vector, then S tokens, then the S-slot mask."""
        if not self.token_dim:
            return self.cond_dim
        return self.cond_dim + self.max_objects * (self.token_dim + 1)

    @property
    def proprio_dim(self) -> int:
        return self.qpos_dim + self.gripper_dim + self.ee_dim

    def obs_shapes(self) -> dict[str, tuple[int, ...]]:
        """Expected unbatched observation shapes, keyed like the environment's obs dict."""
        return {
            "qpos": (self.qpos_dim,), "gripper": (self.gripper_dim,), "ee_pos": (self.ee_dim,),
            "objects": (self.max_objects, self.object_dim), "object_mask": (self.max_objects,),
        }

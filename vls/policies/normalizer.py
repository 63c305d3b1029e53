"""Normalization statistics stored with a policy (as buffers, so they travel in its safetensors).

Actions are mapped min-max to [-1, 1] per dimension (a constant dimension maps to 0).
Proprioception is standardized (mean/std); object positions are standardized over the filled
slots, and each slot's offset from the end effector is divided by its own std. The object kind
column is categorical and passes through untouched.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from vls.policies.config import PolicyConfig

_MIN_STD = 1e-2  # floor for standard deviations (metres / radians / gripper units)
_MIN_RANGE = 1e-6


class Normalizer(nn.Module):
    """Holds ``action_low/high (D,)``, ``proprio_mean/std (P,)``, ``obj_mean/std (3,)``, ``rel_std (3,)``."""

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        D, P = cfg.action_dim, cfg.proprio_dim
        self.register_buffer("action_low", -torch.ones(D))
        self.register_buffer("action_high", torch.ones(D))
        self.register_buffer("proprio_mean", torch.zeros(P))
        self.register_buffer("proprio_std", torch.ones(P))
        self.register_buffer("obj_mean", torch.zeros(3))
        self.register_buffer("obj_std", torch.ones(3))
        self.register_buffer("rel_std", torch.ones(3))

    @torch.no_grad()
    def fit(self, actions: Tensor, proprio: Tensor, objects: Tensor, mask: Tensor) -> Normalizer:
        """Set the statistics from data.

        actions (N, T, D) or (N, D); proprio (N, P); objects (N, S, 4); mask (N, S).
        """
        a = actions.reshape(-1, actions.shape[-1]).double()
        self.action_low.copy_(a.min(0).values)
        self.action_high.copy_(a.max(0).values)
        self.proprio_mean.copy_(proprio.double().mean(0))
        self.proprio_std.copy_(proprio.double().std(0).clamp_min(_MIN_STD))
        valid = mask > 0.5
        if not valid.any():
            raise ValueError("cannot fit normalization: no observation has any object in its slots")
        xyz = objects[..., :3][valid].double()  # (M, 3)
        self.obj_mean.copy_(xyz.mean(0))
        self.obj_std.copy_(xyz.std(0).clamp_min(_MIN_STD) if len(xyz) > 1 else torch.ones(3))
        ee = proprio[:, -3:].double()[:, None, :].expand(-1, objects.shape[1], -1)[valid]
        rel = xyz - ee
        self.rel_std.copy_(rel.std(0).clamp_min(_MIN_STD) if len(rel) > 1 else torch.ones(3))
        return self

    def _action_scale(self) -> tuple[Tensor, Tensor, Tensor]:
        span = self.action_high - self.action_low
        varies = span > _MIN_RANGE
        half = torch.where(varies, span / 2, torch.ones_like(span))
        center = (self.action_high + self.action_low) / 2
        return half, center, varies

    def normalize_action(self, a: Tensor) -> Tensor:
        """Environment actions ``(..., D)`` -> normalized ``(..., D)`` in [-1, 1] on the data;
        a dimension that never varied in the data maps to 0."""
        half, center, varies = self._action_scale()
        x = (a - center.to(a.dtype)) / half.to(a.dtype)
        return torch.where(varies, x, torch.zeros_like(x))

    def unnormalize_action(self, x: Tensor) -> Tensor:
        """Normalized ``(..., D)`` -> environment actions ``(..., D)`` (differentiable); a
        dimension that never varied in the data returns its constant."""
        half, center, varies = self._action_scale()
        return center.to(x.dtype) + x * (half * varies).to(x.dtype)

    def normalize_obs(self, proprio: Tensor, objects: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """``proprio (B, P), objects (B, S, 4)`` -> ``(proprio_n (B, P), xyz_n (B, S, 3),
        rel_n (B, S, 3))``; the last three proprio entries are the end-effector position."""
        dtype = proprio.dtype
        p = (proprio - self.proprio_mean.to(dtype)) / self.proprio_std.to(dtype)
        xyz = objects[..., :3]
        xyz_n = (xyz - self.obj_mean.to(dtype)) / self.obj_std.to(dtype)
        rel = (xyz - proprio[:, None, -3:]) / self.rel_std.to(dtype)
        return p, xyz_n, rel

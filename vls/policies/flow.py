"""Flow-matching policy: rectified-flow velocity, sampled with Euler or the stochastic sampler.

Time convention (``vls.policies.schedulers``): ``t`` runs from 0 (pure noise) to 1 (clean
action); ``x_t = t a + (1 - t) ε`` and the network predicts ``v = a - ε``. Training draws ``t``
uniformly from [0, 1). The network sees ``t * flow_time_scale`` as its time input, so its
sinusoidal embedding covers the same range as the diffusion policy's integer steps.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torch.nn import functional as F

from vls.policies.config import PolicyConfig
from vls.policies.model import ChunkPolicy, register_policy
from vls.policies.schedulers import FlowSchedule


@register_policy("flow")
class FlowPolicy(ChunkPolicy):
    """Velocity-prediction chunk policy on the rectified-flow path."""

    def __init__(self, cfg: PolicyConfig) -> None:
        if cfg.kind != "flow":
            raise ValueError(f"FlowPolicy needs kind='flow', got {cfg.kind!r}")
        super().__init__(cfg)
        self.schedule = FlowSchedule()

    def network_time(self, time: int | float | Tensor, batch: int) -> Tensor:
        t = torch.as_tensor(time, dtype=torch.float32)
        if t.dim() == 0:
            t = t.expand(batch)
        return t * self.cfg.flow_time_scale

    def loss(self, actions_n: Tensor, cond: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Velocity MSE at ``t ~ U[0, 1)``. ``actions_n (B, T, D)`` normalized, ``cond (B, C)``."""
        B = actions_n.shape[0]
        dev = actions_n.device
        eps = torch.randn(actions_n.shape, generator=generator, device=dev)
        t = torch.rand((B,), generator=generator, device=dev)
        x_t = self.schedule.interpolate(actions_n, eps, t)
        target = self.schedule.target_velocity(actions_n, eps)
        return F.mse_loss(self.model_output(x_t, t, cond), target)

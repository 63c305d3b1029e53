"""Diffusion policy: ε-prediction on a DDPM schedule, sampled with DDIM (``eta``) or DDPM.

Time convention (``vls.policies.schedulers``): integer steps ``k = K..1``, ``k = 0`` clean;
``x_k = sqrt(ᾱ_k) a + sqrt(1 - ᾱ_k) ε``. Training draws ``k`` uniformly from ``1..K`` and
regresses the network output on ``ε``. The network sees ``k`` itself as its time input.
"""

from __future__ import annotations

import torch
from torch import Tensor
from torch.nn import functional as F

from vls.policies.config import PolicyConfig
from vls.policies.model import ChunkPolicy, register_policy
from vls.policies.schedulers import DiffusionSchedule


@register_policy("diffusion")
class DiffusionPolicy(ChunkPolicy):
    """ε-prediction chunk policy; ``schedule.alpha_bar(k)``, ``schedule.alpha(k)`` give ᾱ_k, α_k."""

    def __init__(self, cfg: PolicyConfig) -> None:
        if cfg.kind != "diffusion":
            raise ValueError(f"DiffusionPolicy needs kind='diffusion', got {cfg.kind!r}")
        super().__init__(cfg)
        self.schedule = DiffusionSchedule(cfg.num_train_steps)

    def network_time(self, time: int | float | Tensor, batch: int) -> Tensor:
        k = torch.as_tensor(time, dtype=torch.float32)
        if k.dim() == 0:
            k = k.expand(batch)
        return k

    def loss(self, actions_n: Tensor, cond: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """ε-MSE at ``k ~ U{1..K}``. ``actions_n (B, T, D)`` normalized, ``cond (B, C)``."""
        B = actions_n.shape[0]
        dev = actions_n.device
        eps = torch.randn(actions_n.shape, generator=generator, device=dev)
        k = torch.randint(1, self.schedule.num_train_steps + 1, (B,), generator=generator, device=dev)
        x_k = self.schedule.add_noise(actions_n, eps, k)
        return F.mse_loss(self.model_output(x_k, k, cond), eps)

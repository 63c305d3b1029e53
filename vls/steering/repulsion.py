"""Repulsion between particles (VLS Eq. 6; Particle Guidance's median-heuristic RBF as an option).

Eq. 6 writes the gradient of the kernel sum ``φ_i = Σ_{j≠i} k(a_i, a_j)``. Following ``+∇φ``
would pull particles together, so the *repulsive* direction used here is ``-∇_{a_i} φ_i``
(pointing away from the other particles); the sampler feeds it into Eq. 2 / Eq. 3 like a reward
gradient, scaled by ``rbf_coef``. Kernels, with ``d = ‖a_i - a_j‖`` over the whole chunk:

* ``"paper"``: ``k = 1 / (d + ε)``, so ``-∇_{a_i} k = (a_i - a_j) / (d · (d + ε)²)``.
* ``"median"``: ``k = exp(-d² / h)``, ``h = med(d²) / log(B + 1)`` (median heuristic, off-diagonal
  pairs), so ``-∇_{a_i} k = (2 / h) · k · (a_i - a_j)``.

Identical particles (copies right after a resample) have no defined direction; their pair adds 0.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor


def pairwise_differences(x: Tensor) -> tuple[Tensor, Tensor]:
    """``x (B, T, D)`` -> differences ``a_i - a_j`` ``(B, B, T·D)`` and distances ``(B, B)``."""
    flat = x.flatten(1)
    diff = flat.unsqueeze(1) - flat.unsqueeze(0)
    return diff, diff.pow(2).sum(-1).sqrt()


def repulsion(x: Tensor, *, kernel: str = "paper", eps: float = 1e-3) -> Tensor:
    """Repulsive direction ``(B, T, D)`` for each particle of ``x (B, T, D)``; zeros for B = 1."""
    B = x.shape[0]
    if B < 2:
        return torch.zeros_like(x)
    diff, dist = pairwise_differences(x)
    off = ~torch.eye(B, dtype=torch.bool, device=x.device)
    if kernel == "paper":
        coeff = 1.0 / (dist.clamp_min(1e-12) * (dist + eps) ** 2)
        coeff = torch.where(off & (dist > 0), coeff, torch.zeros_like(coeff))
    elif kernel == "median":
        sq = dist.pow(2)
        h = sq[off].median() / math.log(B + 1)
        if not h > 0:  # all particles identical
            return torch.zeros_like(x)
        coeff = torch.where(off, (2.0 / h) * torch.exp(-sq / h), torch.zeros_like(sq))
    else:
        raise ValueError(f"unknown repulsion kernel {kernel!r}; choose 'paper' or 'median'")
    return (coeff.unsqueeze(-1) * diff).sum(1).view_as(x)


def mean_pairwise_distance(x: Tensor) -> Tensor:
    """Mean ``‖a_i - a_j‖`` over pairs ``i ≠ j`` of ``x (B, T, D)`` (0-dim; 0 for B = 1)."""
    B = x.shape[0]
    if B < 2:
        return x.new_zeros(())
    _, dist = pairwise_differences(x)
    return dist.sum() / (B * (B - 1))

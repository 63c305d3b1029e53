"""Feynman–Kac resampling of particles: log-weight bookkeeping, ESS, multinomial/systematic draws.

Weighting (documented and tested, since FK-steering's issue #12 got it wrong): every particle
carries a log-weight ``log_w`` and the reward ``r_prev`` its history was last weighted with.
At each scoring step the incremental log-potential is added,

* ``"difference"``: ``log_w += (R_k - r_prev) / τ`` and ``r_prev = R_k`` (``r_prev`` starts at 0),
  so after any number of steps without resampling ``log_w = (R_now - R_at_last_resample) / τ``
  and the product of potentials along a history telescopes to ``exp(R_final / τ)``: the
  weighted particles target the tilt ``p(a) · exp(R(a) / τ)``;
* ``"immediate"``: ``log_w += R_k / τ`` (the paper's ``G = exp(R)`` taken at every step),

and weights are **multiplied** across steps that do not resample, never replaced by the latest
potential. A resample draws ancestors from the normalized weights, gathers ``r_prev`` with
the particles and resets ``log_w`` to zero (the resampled set is equally weighted).
"""

from __future__ import annotations

import torch
from torch import Tensor


def normalized_weights(log_w: Tensor) -> Tensor:
    """``log_w (B,)`` -> weights ``(B,)`` summing to 1."""
    return torch.softmax(log_w, dim=0)


def effective_sample_size(log_w: Tensor) -> Tensor:
    """ESS ``(Σ w)² / Σ w² = 1 / Σ ŵ²`` of the (unnormalized) log-weights ``(B,)``; 0-dim."""
    w = normalized_weights(log_w)
    return 1.0 / w.pow(2).sum()


def update_log_weights(
    log_w: Tensor, reward: Tensor, r_prev: Tensor, *, tau: float, potential: str = "difference",
) -> tuple[Tensor, Tensor]:
    """Add one step's log-potential. ``log_w, reward, r_prev (B,)`` -> ``(log_w, r_prev)``."""
    if potential == "difference":
        return log_w + (reward - r_prev) / tau, reward
    if potential == "immediate":
        return log_w + reward / tau, reward
    raise ValueError(f"unknown FK potential {potential!r}; choose 'difference' or 'immediate'")


def multinomial_resample(weights: Tensor, generator: torch.Generator | None) -> Tensor:
    """``B`` ancestor indices ``(B,)`` drawn i.i.d. from ``weights (B,)``."""
    B = weights.shape[0]
    return torch.multinomial(weights, B, replacement=True, generator=generator)


def systematic_resample(weights: Tensor, generator: torch.Generator | None) -> Tensor:
    """``B`` ancestor indices ``(B,)`` from one uniform draw: ``u_i = (U + i) / B`` against the CDF.

    Each particle is copied ``floor(B w_i)`` or ``ceil(B w_i)`` times (lower variance than
    multinomial). Indices come out sorted.
    """
    B = weights.shape[0]
    u = (torch.rand((), generator=generator, device=weights.device, dtype=weights.dtype)
         + torch.arange(B, device=weights.device, dtype=weights.dtype)) / B
    cdf = torch.cumsum(weights, dim=0)
    return torch.searchsorted(cdf, u, right=True).clamp(max=B - 1)


def resample_indices(weights: Tensor, method: str, generator: torch.Generator | None) -> Tensor:
    """Dispatch to ``multinomial_resample`` or ``systematic_resample``."""
    if method == "multinomial":
        return multinomial_resample(weights, generator)
    if method == "systematic":
        return systematic_resample(weights, generator)
    raise ValueError(f"unknown resampling method {method!r}; choose 'multinomial' or 'systematic'")


def should_resample(
    step: int, ess: float, batch_size: int, *, trigger: str, ess_threshold: float, interval: int,
) -> bool:
    """``"ess"``: ``ess < ess_threshold · B``; ``"interval"``: on steps ``interval-1, 2·interval-1, …``
    (0-based; ``interval = 1`` is every step)."""
    if trigger == "ess":
        return ess < ess_threshold * batch_size
    if trigger == "interval":
        return (step + 1) % interval == 0
    raise ValueError(f"unknown resampling trigger {trigger!r}; choose 'ess' or 'interval'")

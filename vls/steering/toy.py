"""Analytic toy policies: a Gaussian mixture over action chunks with exact ε and exact velocity.

``GaussianMixturePolicy`` implements ``vls.policies.base.DenoisingPolicy`` for a prior
``p(a) = Σ_j π_j N(a; μ_j, s_j² I)`` over chunks ``a (T, D)`` (the default is a 2-D mixture,
``T = 1``, ``D = 2``). Its network outputs are the exact ones of a perfectly trained model:

* diffusion, ``x_k = sqrt(ᾱ_k) a + sqrt(1 - ᾱ_k) ε``: the marginal is the mixture with means
  ``sqrt(ᾱ_k) μ_j`` and variances ``ᾱ_k s_j² + 1 - ᾱ_k``; ``ε(x) = -sqrt(1 - ᾱ_k) ∇ log p_k(x)``;
* flow, ``x_t = t a + (1 - t) ε`` (t: 0 noise -> 1 action): with ``σ_j² = t² s_j² + (1 - t)²``,
  ``v(x) = Σ_j r_j(x) [μ_j + (t s_j² - (1 - t)) / σ_j² · (x - t μ_j)]``, ``r_j`` the posterior
  responsibilities, i.e. ``E[a - ε | x_t]``.

``tilted_mixture`` gives the exact tilt ``p(a) exp(c·a / τ)`` for a linear reward, against which
the FK resampling is tested. ``PlanarTrajectory`` is the matching adapter: it reads the first
(up to three) action coordinates as an end-effector position in metres.
"""

from __future__ import annotations

import math
from typing import Literal

import torch
from torch import Tensor

from vls.policies.schedulers import DiffusionSchedule, FlowSchedule


class GaussianMixturePolicy:
    """Exact denoiser of an isotropic Gaussian mixture over ``(T, D)`` chunks.

    means: ``(J, T, D)`` or ``(J, D)`` (then ``T = 1``), in environment units.
    stds: ``(J,)`` component standard deviations; weights: ``(J,)`` mixture weights (normalized).
    scale, offset: ``unnormalize(x) = x · scale + offset`` (the mixture lives in normalized
    space; identity by default).
    """

    def __init__(
        self, means, stds, weights, *, kind: Literal["diffusion", "flow"] = "diffusion",
        num_train_steps: int = 100, scale: float = 1.0, offset: float = 0.0,
        device: str | torch.device = "cpu",
    ) -> None:
        if kind not in ("diffusion", "flow"):
            raise ValueError(f"kind must be 'diffusion' or 'flow', got {kind!r}")
        means = torch.as_tensor(means, dtype=torch.float64)
        if means.dim() == 2:
            means = means.unsqueeze(1)
        if means.dim() != 3:
            raise ValueError(f"means must be (J, T, D) or (J, D), got shape {tuple(means.shape)}")
        stds = torch.as_tensor(stds, dtype=torch.float64).flatten()
        weights = torch.as_tensor(weights, dtype=torch.float64).flatten()
        J = means.shape[0]
        if stds.shape != (J,) or weights.shape != (J,):
            raise ValueError(f"stds and weights need {J} entries, got {tuple(stds.shape)} and "
                             f"{tuple(weights.shape)}")
        if (stds <= 0).any() or (weights <= 0).any():
            raise ValueError("stds and weights must be positive")
        self.kind = kind
        self.device = torch.device(device)
        self.horizon, self.action_dim = int(means.shape[1]), int(means.shape[2])
        self.schedule = DiffusionSchedule(num_train_steps) if kind == "diffusion" else FlowSchedule()
        self.means = (means - offset) / scale          # normalized-space means, float64
        self.stds = stds / abs(scale)
        self.weights = weights / weights.sum()
        self.scale, self.offset = float(scale), float(offset)
        self.env_means, self.env_stds = means, stds

    def encode(self, obs=None) -> Tensor:
        """The toy ignores observations: conditioning ``(1, 1)`` zeros."""
        return torch.zeros(1, 1, device=self.device)

    def _marginal(self, time) -> tuple[Tensor, Tensor, Tensor]:
        """Per-component (mean scale, std of a, noise std) at ``time``: x = c·a + n·ε."""
        if self.kind == "diffusion":
            ab = self.schedule.alpha_bar(int(time))
            return _f64(math.sqrt(ab)), self.stds, _f64(math.sqrt(1 - ab))
        t = float(time)
        return _f64(t), self.stds, _f64(1 - t)

    def model_output(self, x: Tensor, time, cond: Tensor) -> Tensor:
        """Exact ε (diffusion) or velocity (flow) for ``x (B, T, D)``; differentiable in ``x``."""
        c, s, n = self._marginal(time)
        dtype = x.dtype
        xf = x.to(torch.float64).flatten(1)                      # (B, n)
        mu = self.means.to(x.device).flatten(1)                  # (J, n)
        s, c, n = s.to(x.device), c.to(x.device), n.to(x.device)
        var = c**2 * s**2 + n**2                                 # (J,)
        diff = xf.unsqueeze(1) - c * mu.unsqueeze(0)             # (B, J, n)
        dim = xf.shape[1]
        logp = (torch.log(self.weights.to(x.device)) - 0.5 * dim * torch.log(var)
                - 0.5 * diff.pow(2).sum(-1) / var)
        resp = torch.softmax(logp, dim=1)                        # (B, J)
        if self.kind == "diffusion":
            score = -(resp.unsqueeze(-1) * diff / var.view(1, -1, 1)).sum(1)
            out = -n * score
        else:
            t = c
            coef = (t * s**2 - (1 - t)) / var                    # (J,)
            v_j = mu.unsqueeze(0) + coef.view(1, -1, 1) * diff
            out = (resp.unsqueeze(-1) * v_j).sum(1)
        return out.view_as(x).to(dtype)

    def unnormalize(self, x: Tensor) -> Tensor:
        return x * self.scale + self.offset

    def normalize(self, actions: Tensor) -> Tensor:
        return (actions - self.offset) / self.scale

    def sample_prior(self, n: int, generator: torch.Generator) -> Tensor:
        """``n`` exact samples ``(n, T, D)`` of the mixture, environment units."""
        comp = torch.multinomial(self.weights.float(), n, replacement=True, generator=generator)
        eps = torch.randn((n, self.horizon, self.action_dim), generator=generator,
                          dtype=torch.float64)
        return (self.env_means[comp] + self.env_stds[comp].view(-1, 1, 1) * eps).float()


def _f64(v: float) -> Tensor:
    return torch.tensor(v, dtype=torch.float64)


def tilted_mixture(means: Tensor, stds: Tensor, weights: Tensor, c: Tensor, tau: float = 1.0):
    """Exact tilt of a mixture by ``exp(c·a / τ)`` (linear reward ``R(a) = c·a``).

    ``means (J, n)``, ``stds (J,)``, ``weights (J,)``, ``c (n,)`` -> (means, stds, weights) of the
    tilted mixture: each component shifts by ``s_j² c / τ`` and is reweighted by
    ``exp(c·μ_j / τ + s_j² ‖c‖² / (2 τ²))``.
    """
    means, stds, weights, c = (torch.as_tensor(v, dtype=torch.float64)
                               for v in (means, stds, weights, c))
    logw = torch.log(weights) + means @ c / tau + stds**2 * c.dot(c) / (2 * tau**2)
    return means + stds.view(-1, 1) ** 2 * c / tau, stds, torch.softmax(logw, 0)


class PlanarTrajectory:
    """Toy adapter: actions ``(B, T, D)`` -> "EE positions" ``(B, T, 3)`` = the first ``min(D, 3)``
    coordinates, zero-padded to three. Differentiable."""

    def __call__(self, actions: Tensor) -> Tensor:
        k = min(actions.shape[-1], 3)
        out = actions[..., :k]
        if k < 3:
            out = torch.cat([out, actions.new_zeros(*actions.shape[:-1], 3 - k)], dim=-1)
        return out

    def trajectory_and_jacobian(self, actions: Tensor) -> tuple[Tensor, Tensor]:
        """The trajectory and its constant per-step Jacobian ``(B, T, 3, min(D, 3))``: ones on
        the diagonal (as ``JointToEETrajectory.trajectory_and_jacobian``, for task-space guidance)."""
        k = min(actions.shape[-1], 3)
        eye = torch.eye(3, k, dtype=actions.dtype, device=actions.device)
        return self(actions).detach(), eye.expand(*actions.shape[:-1], 3, k)

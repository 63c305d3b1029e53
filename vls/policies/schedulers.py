"""Stateless noise schedules for diffusion (DDPM/DDIM) and flow-matching (rectified flow) policies.

A scheduler is a pure table of coefficients plus ``step`` functions; no step counter lives inside.
The steering sampler and the plain policy sampler drive the same functions one step at a time.

Time conventions (tested in ``tests/vls/test_schedulers.py``):

* **Diffusion**: integer steps ``k = K..1`` with ``K = num_train_steps``; ``k = 0`` is the clean
  action and ``alpha_bar(0) = 1``. ``x_k = sqrt(ab_k) * a + sqrt(1 - ab_k) * eps``; the network
  predicts ``eps``. Sampling walks a decreasing list ``timesteps(n) = [K, ..., k_1]`` and each
  ``step`` goes from ``k`` to ``k_next < k`` (``k_next = 0`` at the end).
* **Flow matching**: continuous time ``t`` from **0 (pure noise) to 1 (clean action)**, the
  convention of the Flow Matching Guide that the VLS paper's Eq. 15 uses, so guidance adds to the
  velocity (Eq. 3): ``x_t = t * a + (1 - t) * eps`` and the network predicts ``v = a - eps``.
  Sampling walks an increasing grid ``times(n) = [0, 1/n, ..., 1]``.

Both schedules answer the same questions, so a sampler never asks which kind of policy it drives
(``Schedule`` below): ``prediction_type`` ("epsilon" / "velocity", as diffusers names it),
``grid(n)`` (the ``(time, time_next)`` pairs of a sampling run, in sampling order),
``step(x, out, time, time_next, noise=, clip=, generator=)``, ``predict_clean(x, out, time)``,
``guidance_scale(time)`` (the factor in front of a reward gradient added to the model output:
Eq. 2's ``-sqrt(1 - ᾱ_k)`` for ε, Eq. 3's ``+1`` for velocity), ``renoise`` (back up to a noisier
time, for MCMC) and ``default_mcmc_steps`` (the VLS paper's M: 4 diffusion, 1 flow).

Shapes: ``x`` is any tensor, typically an action chunk ``(B, T, D)``; coefficients broadcast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar, Literal, Protocol, runtime_checkable

import torch
from torch import Tensor


def _randn_like(x: Tensor, generator: torch.Generator | None) -> Tensor:
    return torch.randn(x.shape, generator=generator, device=x.device, dtype=x.dtype)


PredictionType = Literal["epsilon", "velocity"]


@runtime_checkable
class Schedule(Protocol):
    """What a sampler needs from a noise schedule; ``time`` is ``k`` (int) or ``t`` (float)."""

    prediction_type: ClassVar[str]
    default_mcmc_steps: ClassVar[int]

    def grid(self, num_steps: int) -> list[tuple]:
        """``(time, time_next)`` pairs in sampling order, ending at the clean level."""

    def step(self, x: Tensor, out: Tensor, time, time_next, *, noise: float = 0.0,
             clip: float | Tensor | None = None,
             generator: torch.Generator | None = None) -> tuple[Tensor, Tensor]:
        """``(x at time_next, clean estimate)`` from the model output ``out`` at ``time``."""

    def predict_clean(self, x: Tensor, out: Tensor, time) -> Tensor:
        """The clean action implied by ``out`` at ``x``; linear in ``out``."""

    def guidance_scale(self, time) -> float:
        """Factor ``c`` so that ``out + λ·c·∇R`` is the guided model output (Eq. 2 / Eq. 3)."""

    def renoise(self, x_next: Tensor, time_next, time,
                generator: torch.Generator | None = None) -> Tensor:
        """Forward transition from ``time_next`` back to the noisier ``time``."""

    def noised(self, x0: Tensor, time, generator: torch.Generator | None = None) -> Tensor:
        """A draw of ``q(x_time | x0)``, the training path from a clean ``x0`` (``x0`` itself at
        the clean level): what inpainting puts where the chunk is given."""


@dataclass(frozen=True)
class DiffusionSchedule:
    """DDPM training schedule (squared-cosine betas) with DDPM/DDIM sampling steps.

    ``alpha_bars[k]`` for ``k = 0..K`` (index 0 is the clean level, 1.0). The network predicts ε.
    """

    prediction_type: ClassVar[str] = "epsilon"
    default_mcmc_steps: ClassVar[int] = 4  # the VLS paper's M for diffusion policies

    num_train_steps: int = 100
    max_beta: float = 0.999

    def __post_init__(self) -> None:
        if self.num_train_steps < 1:
            raise ValueError(f"num_train_steps must be >= 1, got {self.num_train_steps}")

    @cached_property
    def alpha_bars(self) -> Tensor:
        """(K+1,) float64 cumulative products, ``alpha_bars[0] = 1`` (computed once: every
        sampler step reads it several times)."""
        K = self.num_train_steps

        def f(t: float) -> float:
            return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

        betas = [min(1 - f((i + 1) / K) / f(i / K), self.max_beta) for i in range(K)]
        ab = torch.cumprod(1 - torch.tensor(betas, dtype=torch.float64), 0)
        return torch.cat([torch.ones(1, dtype=torch.float64), ab])

    def alpha_bar(self, k: int) -> float:
        """Cumulative signal coefficient ``ᾱ_k`` at integer step ``k`` (``ᾱ_0 = 1``)."""
        return float(self.alpha_bars[k])

    def alpha(self, k: int) -> float:
        """Per-step ``α_k = ᾱ_k / ᾱ_{k-1}`` for ``k >= 1``."""
        return self.alpha_bar(k) / self.alpha_bar(k - 1)

    def timesteps(self, num_steps: int) -> list[int]:
        """Decreasing integer steps ``[K, ..., k_1]`` (``num_steps`` of them, all >= 1)."""
        K = self.num_train_steps
        if not 1 <= num_steps <= K:
            raise ValueError(f"num_steps must be in [1, {K}], got {num_steps}")
        ks = torch.linspace(K, 1, num_steps).round().long().tolist()
        return sorted(set(ks), reverse=True)

    def grid(self, num_steps: int) -> list[tuple[int, int]]:
        """Pairs ``(k, k_next)`` walking ``timesteps(num_steps)`` down to ``k_next = 0``."""
        ks = self.timesteps(num_steps)
        return list(zip(ks, ks[1:] + [0], strict=True))

    def add_noise(self, x0: Tensor, eps: Tensor, k: Tensor | int) -> Tensor:
        """Forward process ``q(x_k | x_0)``. ``k`` is an int or a (B,) long tensor."""
        ab = self.alpha_bars.to(x0.device, x0.dtype)[k]
        if isinstance(k, Tensor):
            ab = ab.view(-1, *([1] * (x0.dim() - 1)))
        return ab.sqrt() * x0 + (1 - ab).sqrt() * eps

    def predict_x0(self, x_k: Tensor, eps: Tensor, k: int) -> Tensor:
        """Clean-action estimate ``x̂0 = (x_k - sqrt(1-ᾱ_k) ε) / sqrt(ᾱ_k)``."""
        ab = self.alpha_bar(k)
        return (x_k - math.sqrt(1 - ab) * eps) / math.sqrt(ab)

    def predict_clean(self, x: Tensor, out: Tensor, time: int) -> Tensor:
        """``predict_x0``: the schedule-independent name."""
        return self.predict_x0(x, out, time)

    def guidance_scale(self, k: int) -> float:
        """Eq. 2: ``ε̂ = ε - λ sqrt(1 - ᾱ_k) ∇R``, so a gradient enters ε with ``-sqrt(1 - ᾱ_k)``."""
        return -self.noise_std(k)

    def step(
        self, x_k: Tensor, eps: Tensor, k: int, k_next: int, *, noise: float = 0.0,
        clip: float | Tensor | None = None, generator: torch.Generator | None = None,
    ) -> tuple[Tensor, Tensor]:
        """One reverse step ``k -> k_next``; ``noise`` is DDIM's η (0 deterministic DDIM,
        1 with consecutive steps is DDPM).

        Returns ``(x_{k_next}, x̂0)``. ``clip`` bounds x̂0 (actions are normalized to [-1, 1]):
        one bound for all channels, or one per channel, ``(D,)``.
        """
        eta = noise
        if not 0 <= k_next < k:
            raise ValueError(f"need 0 <= k_next < k, got k={k}, k_next={k_next}")
        ab, ab_next = self.alpha_bar(k), self.alpha_bar(k_next)
        x0 = self.predict_x0(x_k, eps, k)
        if clip is not None:
            x0 = x0.clamp(-clip, clip)
            eps = (x_k - math.sqrt(ab) * x0) / math.sqrt(1 - ab)
        sigma = eta * math.sqrt((1 - ab_next) / (1 - ab) * (1 - ab / ab_next))
        x_next = math.sqrt(ab_next) * x0 + math.sqrt(max(1 - ab_next - sigma**2, 0.0)) * eps
        if sigma > 0:
            x_next = x_next + sigma * _randn_like(x_k, generator)
        return x_next, x0

    def renoise(
        self, x_next: Tensor, k_next: int, k: int, generator: torch.Generator | None = None,
    ) -> Tensor:
        """Forward transition ``q(x_k | x_{k_next})`` back up to noise level ``k > k_next``
        (used between MCMC inner updates)."""
        ratio = self.alpha_bar(k) / self.alpha_bar(k_next)
        return math.sqrt(ratio) * x_next + math.sqrt(1 - ratio) * _randn_like(x_next, generator)

    def noised(self, x0: Tensor, k: int, generator: torch.Generator | None = None) -> Tensor:
        """``q(x_k | x_0)`` drawn with ``generator``; ``x0`` itself at ``k = 0``."""
        if k == 0:
            return x0
        return self.add_noise(x0, _randn_like(x0, generator), k)

    def noise_std(self, k: int) -> float:
        """``sqrt(1 - ᾱ_k)``, the factor in front of the guidance gradient in Eq. 2."""
        return math.sqrt(1 - self.alpha_bar(k))


@dataclass(frozen=True)
class FlowSchedule:
    """Rectified-flow time grid and Euler / stochastic steps; t: 0 = noise, 1 = action. The
    network predicts the velocity ``v = a - ε``."""

    prediction_type: ClassVar[str] = "velocity"
    default_mcmc_steps: ClassVar[int] = 1  # the VLS paper's M for flow policies

    def times(self, num_steps: int) -> list[float]:
        """Increasing grid ``[0, 1/n, ..., 1]`` of ``num_steps + 1`` points."""
        if num_steps < 1:
            raise ValueError(f"num_steps must be >= 1, got {num_steps}")
        return [i / num_steps for i in range(num_steps + 1)]

    def grid(self, num_steps: int) -> list[tuple[float, float]]:
        """Pairs ``(t, t_next)`` walking ``times(num_steps)`` up to ``t_next = 1``."""
        ts = self.times(num_steps)
        return list(zip(ts[:-1], ts[1:], strict=True))

    @staticmethod
    def interpolate(x1: Tensor, eps: Tensor, t: Tensor | float) -> Tensor:
        """Training path ``x_t = t·a + (1-t)·ε``; ``t`` a float or (B,) tensor."""
        if isinstance(t, Tensor):
            t = t.view(-1, *([1] * (x1.dim() - 1)))
        return t * x1 + (1 - t) * eps

    @staticmethod
    def target_velocity(x1: Tensor, eps: Tensor) -> Tensor:
        """Regression target ``v = a - ε``."""
        return x1 - eps

    @staticmethod
    def predict_x1(x_t: Tensor, v: Tensor, t: float) -> Tensor:
        """Clean-action estimate ``x̂1 = x_t + (1 - t) v``."""
        return x_t + (1 - t) * v

    def predict_clean(self, x: Tensor, out: Tensor, time: float) -> Tensor:
        """``predict_x1``: the schedule-independent name."""
        return self.predict_x1(x, out, time)

    @staticmethod
    def guidance_scale(t: float) -> float:
        """Eq. 3: ``v̂ = v + λ ∇R``, so a gradient enters the velocity with ``+1``."""
        return 1.0

    def step(
        self, x_t: Tensor, v: Tensor, t: float, t_next: float, *, noise: float = 0.0,
        clip: float | Tensor | None = None, generator: torch.Generator | None = None,
    ) -> tuple[Tensor, Tensor]:
        """One step ``t -> t_next > t``. Returns ``(x_{t_next}, x̂1)``.

        ``noise = 0`` is exactly Euler (``x + (t_next - t) v``). ``noise = η ∈ (0, 1]`` is the
        flow analogue of DDIM's η: with ``x̂1`` and the implied noise ``ε̂ = x_t - t v``,

            x_{t_next} = t_next x̂1 + sqrt((1 - t_next)² - c²) ε̂ + c ξ,   ξ ~ N(0, I),

        where ``c = η · c_max`` and ``c_max`` is the std of the forward-process posterior
        ``q(x_{t_next} | x_t, a)`` (the DDPM variance of this path). ``η = 1`` is the DDPM-like
        sampler; for every η the marginals converge to the path ``t·a + (1-t)·ε`` as steps
        shrink (tested on Gaussian data, where the exact velocity is known). The fresh noise lets resampled
        copies of a particle diverge. (Re-drawing a fixed share of ε̂ regardless of the step size
        would shrink the sample spread toward the posterior mean.)

        ``clip`` bounds x̂1 as ``DiffusionSchedule.step`` bounds x̂0 (the implied noise is then
        re-derived from the clipped estimate); ``None``: unbounded, the flow samplers' default.
        """
        if not t < t_next <= 1:
            raise ValueError(f"need t < t_next <= 1, got t={t}, t_next={t_next}")
        if not 0.0 <= noise <= 1.0:
            raise ValueError(f"noise must be in [0, 1], got {noise}")
        x1 = self.predict_x1(x_t, v, t)
        eps = x_t - t * v
        if clip is not None:
            x1 = x1.clamp(-clip, clip)
            eps = (x_t - t * x1) / (1 - t)
        if noise > 0 and t_next < 1:
            c = noise * self.posterior_std(t, t_next)
            s_next = 1 - t_next
            return t_next * x1 + math.sqrt(max(s_next**2 - c**2, 0.0)) * eps + c * _randn_like(x_t, generator), x1
        return t_next * x1 + (1 - t_next) * eps, x1

    @staticmethod
    def posterior_std(t: float, t_next: float) -> float:
        """Std of ``q(x_{t_next} | x_t, a)`` for ``t < t_next < 1`` on the path ``t·a + (1-t)·ε``."""
        s_t, s_next = 1 - t, 1 - t_next
        ratio = t / t_next
        return s_next * math.sqrt(max(s_t**2 - (ratio * s_next) ** 2, 0.0)) / s_t

    @staticmethod
    def noised(x1: Tensor, t: float, generator: torch.Generator | None = None) -> Tensor:
        """``t·a + (1-t)·ε`` drawn with ``generator``; ``a`` itself at ``t = 1``."""
        if t >= 1:
            return x1
        return FlowSchedule.interpolate(x1, _randn_like(x1, generator), t)

    @staticmethod
    def renoise(
        x_next: Tensor, t_next: float, t: float, generator: torch.Generator | None = None,
    ) -> Tensor:
        """Transition back from ``t_next`` to the noisier time ``t < t_next`` (MCMC inner updates)."""
        if not 0 <= t < t_next:
            raise ValueError(f"need 0 <= t < t_next, got t={t}, t_next={t_next}")
        scale = t / t_next
        std = math.sqrt(max((1 - t) ** 2 - (scale * (1 - t_next)) ** 2, 0.0))
        return scale * x_next + std * _randn_like(x_next, generator)

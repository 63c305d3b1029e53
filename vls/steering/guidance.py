"""Base prediction, reward scoring with its gradient, and the guidance correction (Eq. 2 / 3).

Guidance is a wrapper around the model output: ``guided = base_out + correction``.

* Diffusion (ε-prediction, Eq. 2): ``ε̂ = ε - λ · sqrt(1 - ᾱ_k) · ∇R``, so the correction is
  ``-λ · sqrt(1 - ᾱ_k) · g``.
* Flow (velocity, t: 0 noise -> 1 action, Eq. 3): ``v̂ = v + λ · ∇R``, correction ``+λ · g``.

``g = ∇_x R`` is taken with autograd through ``policy.unnormalize``, the action-to-trajectory
adapter and the reward function, with respect to the *normalized* chunk ``x (B, T, D)`` the
sampler moves. With ``score_on="x0"`` the reward is scored on the clean-action estimate of the
step and the gradient also runs through the network. ``score_on="x0_direct"`` scores the same
clean estimate but treats the network output as a constant, so the gradient reaches ``x`` only
through the estimate's formula (``∂x̂0/∂x_k = I / sqrt(ᾱ_k)`` for diffusion, ``∂x̂1/∂x_t = I`` for
flow): the geometry of x̂0 at the cost of ``"noisy"`` (no backward pass through the network).

A reward function is VLM-written code: when it raises, returns the wrong shape, or gives a
non-finite reward or gradient for any particle, ``score_particles`` reports an ``error`` instead
of failing, and the sampler turns guidance off for the rest of that chunk.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor
from torch.profiler import record_function

from vls.policies.base import DenoisingPolicy
from vls.steering.task_space import TaskSpaceStep

NormalizedReward = Callable[[Tensor], Tensor]  # normalized chunk (B, T, D) -> reward (B,)


def normalized_reward(policy: DenoisingPolicy, adapter, reward_fn, action_reward=None) -> NormalizedReward:
    """``x (B, T, D)`` normalized -> ``reward_fn(adapter(a))`` ``(B,)`` with ``a =
    policy.unnormalize(x)``, plus ``action_reward(a)`` when given (a term on the actions
    themselves, e.g. ``vls.steering.grasp_hold``)."""

    def reward(x: Tensor) -> Tensor:
        actions = policy.unnormalize(x)
        r = reward_fn(adapter(actions))
        return r if action_reward is None else r + action_reward(actions)

    return reward


def base_prediction(policy: DenoisingPolicy, x: Tensor, time: int | float, cond: Tensor) -> Tensor:
    """The frozen policy's ε (diffusion) or v (flow) for ``x (B, T, D)``, without a graph."""
    with torch.no_grad(), record_function("steer/base_prediction"):
        return policy.model_output(x, time, cond)


def clean_estimate(policy: DenoisingPolicy, x: Tensor, out: Tensor, time: int | float) -> Tensor:
    """x̂0 (diffusion) or x̂1 (flow) implied by the model output ``out`` at ``x (B, T, D)``."""
    return policy.schedule.predict_clean(x, out, time)


@dataclass
class Scored:
    """One evaluation of the particles at one noise level.

    out: base model output ``(B, T, D)``, detached.
    reward: ``(B,)`` detached, or ``None`` when not asked for or unusable.
    grad: ``∇_x R (B, T, D)`` detached, or ``None`` when not asked for or unusable.
    error: why the reward could not be used (``None`` when it could).
    """

    out: Tensor
    reward: Tensor | None = None
    grad: Tensor | None = None
    error: str | None = None


def score_particles(
    policy: DenoisingPolicy, x: Tensor, time: int | float, cond: Tensor,
    reward: NormalizedReward | None, *, score_on: str, need_reward: bool, need_grad: bool,
    task_space: TaskSpaceStep | None = None,
) -> Scored:
    """Base prediction at ``x (B, T, D)`` plus, when asked, the reward and its gradient.

    ``score_on="noisy"`` scores ``x`` itself; ``"x0"`` scores the clean estimate (through the
    network when a gradient is needed); ``"x0_direct"`` scores the clean estimate with the
    network output held constant. With ``task_space`` (``vls.steering.task_space``) the gradient is
    its damped least-squares step at the scored chunk, mapped back to ``x`` through the
    estimate. Failures of the reward come back in ``error``.
    """
    if reward is None or not (need_reward or need_grad):
        return Scored(base_prediction(policy, x, time, cond))
    B = x.shape[0]
    if not need_grad:
        out = base_prediction(policy, x, time, cond)
        target = x if score_on == "noisy" else clean_estimate(policy, x, out, time)
        try:
            with torch.no_grad(), record_function("steer/reward"):
                r = reward(target)
        except Exception as exc:  # generated code may raise anything
            return Scored(out, error=f"reward raised {type(exc).__name__}: {exc}")
        return _checked(out, r, None, B)

    if score_on == "x0":   # the gradient runs through the network: x itself is the leaf
        xg = x.detach().requires_grad_(True)
        with torch.enable_grad(), record_function("steer/base_prediction"):
            out = policy.model_output(xg, time, cond)
            target = clean_estimate(policy, xg, out, time)
    else:                  # "noisy" / "x0_direct": the scored chunk is the leaf, out a constant
        out = base_prediction(policy, x, time, cond)
        xg = target = (x if score_on == "noisy" else clean_estimate(policy, x, out, time)
                       ).detach().requires_grad_(True)
    with torch.enable_grad():
        try:
            with record_function("steer/reward"):
                if task_space is None:
                    r = reward(target)
                else:
                    r, step = task_space(target)
                if not isinstance(r, Tensor) or tuple(r.shape) != (B,):
                    return Scored(out.detach(), error=_shape_error(r, B))
                if task_space is not None:
                    g = step if target is xg else torch.autograd.grad(target, xg, step)[0]
                elif r.requires_grad:
                    (g,) = torch.autograd.grad(r.sum(), xg, allow_unused=True)
                else:
                    g = None
        except Exception as exc:  # generated code may raise anything
            return Scored(out.detach(), error=f"reward raised {type(exc).__name__}: {exc}")
    if score_on == "x0_direct" and g is not None:
        g = through_estimate(policy, g, time)
    g = torch.zeros_like(x) if g is None else g
    return _checked(out.detach(), r.detach(), g.detach(), B)


def _shape_error(r, B: int) -> str:
    shape = tuple(r.shape) if isinstance(r, Tensor) else type(r).__name__
    return f"reward returned {shape}, expected a tensor of shape ({B},), one value per particle"


def _checked(out: Tensor, r, g: Tensor | None, B: int) -> Scored:
    if not isinstance(r, Tensor) or tuple(r.shape) != (B,):
        return Scored(out, error=_shape_error(r, B))
    bad = ~torch.isfinite(r)
    if bad.any():
        return Scored(out, error=f"reward is NaN/inf for particle(s) {_indices(bad)}")
    if g is not None:
        bad = ~torch.isfinite(g).flatten(1).all(dim=1)
        if bad.any():
            return Scored(out, error=f"reward gradient is NaN/inf for particle(s) {_indices(bad)}")
    return Scored(out, r, g)


def _indices(mask: Tensor) -> list[int]:
    return torch.nonzero(mask).flatten().tolist()[:10]


def guidance_correction(
    policy: DenoisingPolicy, time: int | float, grad: Tensor, scale: float,
) -> Tensor:
    """Additive correction to the model output that turns it into Eq. 2 (diffusion) or Eq. 3
    (flow) with gradient ``grad (B, T, D)`` and scale ``scale`` (λ, or the RBF coefficient):
    ``scale · schedule.guidance_scale(time) · grad``."""
    return scale * policy.schedule.guidance_scale(time) * grad


def through_estimate(policy: DenoisingPolicy, grad: Tensor, time: int | float) -> Tensor:
    """A gradient ``grad (B, T, D)`` with respect to the clean estimate, taken back to ``x`` with
    the network output held constant (``score_on="x0_direct"``): the estimate is affine in ``x``
    with slope ``c·I`` (``1 / sqrt(ᾱ_k)`` for diffusion, 1 for flow), so the vector-Jacobian
    product is the estimate of ``(grad, out = 0)`` -- no graph through the estimate needed."""
    return clean_estimate(policy, grad, torch.zeros_like(grad), time)


def clean_shift(policy: DenoisingPolicy, correction: Tensor, time: int | float) -> Tensor:
    """How much an additive ``correction (B, T, D)`` to the model output moves the clean estimate:
    ``-sqrt(1 - ᾱ_k) / sqrt(ᾱ_k) · correction`` (diffusion), ``(1 - t) · correction`` (flow).
    Both estimates are linear in the model output, so this is the estimate of a zero chunk."""
    return clean_estimate(policy, torch.zeros_like(correction), correction, time)


def clip_clean_shift(
    policy: DenoisingPolicy, correction: Tensor, time: int | float, max_rms: float | None,
) -> Tensor:
    """Scale each particle's ``correction (B, T, D)`` down so the shift it causes in the clean
    estimate (``clean_shift``) has RMS per element at most ``max_rms``; ``None``: unchanged."""
    if max_rms is None:
        return correction
    rms = clean_shift(policy, correction, time).flatten(1).pow(2).mean(dim=1).sqrt()
    factor = (max_rms / rms.clamp_min(1e-12)).clamp(max=1.0)
    return correction * factor.view(-1, *([1] * (correction.dim() - 1)))


def clip_correction(correction: Tensor, max_rms: float | None) -> Tensor:
    """Scale each particle's ``correction (B, T, D)`` down so its RMS per element is at most
    ``max_rms``; the direction is kept. ``None`` returns it unchanged."""
    if max_rms is None:
        return correction
    rms = correction.flatten(1).pow(2).mean(dim=1).sqrt()
    factor = (max_rms / rms.clamp_min(1e-12)).clamp(max=1.0)
    return correction * factor.view(-1, *([1] * (correction.dim() - 1)))

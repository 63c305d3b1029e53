"""Plain (unsteered) sampling loops for the base policies, written out step by step.

These are the reference loops that ``vls.steering`` extends: start from Gaussian noise
``(B, T, D)``, ask the policy for ε or v, take one stateless scheduler step, repeat.

* Diffusion: steps ``k = K..1`` from ``schedule.timesteps(n)``; each step goes ``k -> k_next``
  (``0`` at the end) with DDIM (``eta = 0``) or DDPM-like noise (``eta = 1``).
* Flow: times ``t = 0, 1/n, ..., 1`` (0 noise, 1 action); Euler (``noise = 0``) or the
  stochastic sampler of ``FlowSchedule.step``.

Same generator state, same inputs on CPU ⇒ bit-identical chunks.
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
from torch import Tensor

from vls.policies.base import DenoisingPolicy


@torch.no_grad()
def sample_diffusion(
    policy: DenoisingPolicy, cond: Tensor, noise: Tensor, num_steps: int, *, eta: float = 0.0,
    clip: float | None = 1.0, generator: torch.Generator | None = None,
    trace: list[Tensor] | None = None,
) -> Tensor:
    """Denoise ``noise (B, T, D)`` given ``cond (1 or B, C)`` -> normalized chunk ``(B, T, D)``.

    ``trace``, when a list, receives the clean-action estimate x̂0 ``(B, T, D)`` of every step.
    """
    schedule = policy.schedule
    ks = schedule.timesteps(num_steps)
    x = noise
    for i, k in enumerate(ks):
        k_next = ks[i + 1] if i + 1 < len(ks) else 0
        eps = policy.model_output(x, k, cond)
        x, x0_hat = schedule.step(x, eps, k, k_next, noise=eta, clip=clip, generator=generator)
        if trace is not None:
            trace.append(x0_hat)
    return x


@torch.no_grad()
def sample_flow(
    policy: DenoisingPolicy, cond: Tensor, noise: Tensor, num_steps: int, *, noise_level: float = 0.0,
    generator: torch.Generator | None = None, trace: list[Tensor] | None = None,
) -> Tensor:
    """Integrate ``noise (B, T, D)`` from t = 0 to 1 given ``cond`` -> normalized chunk ``(B, T, D)``.

    ``trace``, when a list, receives the clean-action estimate x̂1 of every step.
    """
    schedule = policy.schedule
    ts = schedule.times(num_steps)
    x = noise
    for t, t_next in zip(ts[:-1], ts[1:], strict=True):
        v = policy.model_output(x, t, cond)
        x, x1_hat = schedule.step(x, v, t, t_next, noise=noise_level, generator=generator)
        if trace is not None:
            trace.append(x1_hat)
    return x


def initial_noise(
    num_samples: int, horizon: int, action_dim: int, *, device: torch.device | str = "cpu",
    generator: torch.Generator | None = None,
) -> Tensor:
    """Standard normal ``(num_samples, horizon, action_dim)`` drawn from ``generator``."""
    return torch.randn((num_samples, horizon, action_dim), generator=generator, device=device)


@torch.no_grad()
def sample_chunk(
    policy, obs: Mapping, num_samples: int = 1, num_steps: int | None = None, *,
    generator: torch.Generator | None = None, noise: Tensor | None = None,
    trace: list[Tensor] | None = None,
) -> Tensor:
    """Observation -> ``num_samples`` unsteered chunks ``(B, T, D)`` in environment units.

    ``num_steps`` defaults to the policy config's ``num_inference_steps``; diffusion uses its
    ``eta`` and ``clip_sample``, flow its ``flow_noise``. ``noise (B, T, D)`` replaces the initial
    draw (then ``num_samples`` must equal ``B``). The result is clipped to the data range.
    """
    cfg = policy.cfg
    steps = cfg.num_inference_steps if num_steps is None else num_steps
    dev = policy.device
    if noise is None:
        if num_samples < 1:
            raise ValueError(f"num_samples must be >= 1, got {num_samples}")
        x = initial_noise(num_samples, policy.horizon, policy.action_dim, device=dev, generator=generator)
    else:
        expected = (num_samples, policy.horizon, policy.action_dim)
        if tuple(noise.shape) != expected:
            raise ValueError(f"noise has shape {tuple(noise.shape)}, expected {expected}")
        x = noise.to(dev)
    cond = policy.encode(obs)
    if policy.kind == "diffusion":
        x = sample_diffusion(policy, cond, x, steps, eta=cfg.eta, clip=cfg.clip_sample,
                             generator=generator, trace=trace)
    elif policy.kind == "flow":
        x = sample_flow(policy, cond, x, steps, noise_level=cfg.flow_noise, generator=generator,
                        trace=trace)
    else:
        raise ValueError(f"unknown policy kind {policy.kind!r}; expected 'diffusion' or 'flow'")
    return policy.unnormalize(x.clamp(-1.0, 1.0))

"""GPC — General Policy Composition (paper 000): a convex combination of frozen policies' scores.

The composed policy's denoiser output is ``ε(w) = w · ε_run + (1 - w) · ε_partner`` (paper
Eq. 6 with two policies, Prop. 4.1's ``ε(w)``), which at every noise level is the score of the
(unnormalized) geometric mixture ``p_run^w · p_partner^(1-w)``: ``ε = -sqrt(1 - ᾱ_k) ∇ log p``
is linear in ``log p``. ``ComposedPolicy`` wraps the two frozen policies behind the
``DenoisingPolicy`` interface, so the one steering sampler drives it unchanged: ``gpc`` samples
it with the plain sampler (``base``'s config), ``gpc-vls`` with VLS guidance, FK and repulsion
on top of the composed score.

Both scores must be in one parametrization on one time grid. The run policy sets both. A flow
partner (velocity ``v``, ``x_t = t a + (1 - t) ε``, t: 0 noise -> 1 action) is read as ε at a
diffusion level ᾱ_k by rescaling the state onto the flow path: with ``s = sqrt(ᾱ) + sqrt(1 - ᾱ)``,
``x_t = x_k / s`` at ``t = sqrt(ᾱ) / s`` carries the same action and noise, and
``ε̂ = x_t - t · v(x_t, t)`` (``flow_as_epsilon``; exact for the optimal models of any data
distribution). Two policies of one kind combine directly.

The test-time weight search (Alg. 1) is ``search_weight``: each weight of
``methods.gpc.search_grid`` (0.0 .. 1.0 by 0.1) scored by a callable, e.g. the success rate of
episodes on tuning seeds.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import torch
from torch import Tensor

from vls.methods.registry import cached, policy_name, register_plugin


def flow_as_epsilon(flow, x: Tensor, alpha_bar: float, cond: Tensor) -> Tensor:
    """ε-prediction at diffusion level ``alpha_bar`` of state ``x (B, T, D)`` from a flow policy."""
    a, b = math.sqrt(alpha_bar), math.sqrt(1.0 - alpha_bar)
    s = a + b
    t = a / s
    x_t = x / s
    return x_t - t * flow.model_output(x_t, t, cond)


class ComposedPolicy:
    """``DenoisingPolicy`` with output ``w · out_run + (1 - w) · out_partner`` (the run policy's
    parametrization, schedule, chunk shape and normalizer). ``encode`` concatenates both
    encodings; ``model_output`` splits them again."""

    def __init__(self, run, partner, weight: float) -> None:
        if (run.horizon, run.action_dim) != (partner.horizon, partner.action_dim):
            raise ValueError(f"GPC needs one action space: the run policy's chunks are "
                             f"{run.horizon}x{run.action_dim}, the partner's {partner.horizon}x{partner.action_dim}")
        if run.kind == "flow" and partner.kind == "diffusion":
            raise ValueError("GPC composes into the run policy's parametrization; a diffusion partner of "
                             "a flow run policy is not supported: run --policy diffusion with partner flow")
        nr, np_ = run.normalizer, partner.normalizer
        if not (torch.allclose(nr.action_low, np_.action_low, atol=1e-5)
                and torch.allclose(nr.action_high, np_.action_high, atol=1e-5)):
            raise ValueError("GPC needs both policies to normalize actions alike (trained on the same "
                             "action range): their action_low/high differ")
        self.run, self.partner, self.weight = run, partner, float(weight)
        self.kind, self.horizon, self.action_dim = run.kind, run.horizon, run.action_dim
        self.schedule, self.cfg, self.normalizer = run.schedule, run.cfg, run.normalizer
        self.n_action_steps = run.n_action_steps
        self._split = run.cfg.encoding_dim

    @property
    def device(self):
        return self.run.device

    def encode(self, obs) -> Tensor:
        return torch.cat([self.run.encode(obs), self.partner.encode(obs)], dim=-1)

    def partner_output(self, x: Tensor, time, cond: Tensor) -> Tensor:
        """The partner's output in the run policy's parametrization at ``time``."""
        if self.partner.kind == self.run.kind:
            return self.partner.model_output(x, time, cond)
        return flow_as_epsilon(self.partner, x, self.schedule.alpha_bar(int(time)), cond)

    def model_output(self, x: Tensor, time, cond: Tensor) -> Tensor:
        c_run, c_partner = cond[:, : self._split], cond[:, self._split:]
        w = self.weight
        if w == 1.0:
            return self.run.model_output(x, time, c_run)
        if w == 0.0:
            return self.partner_output(x, time, c_partner)
        return w * self.run.model_output(x, time, c_run) + (1 - w) * self.partner_output(x, time, c_partner)

    def unnormalize(self, x: Tensor) -> Tensor:
        return self.run.unnormalize(x)

    def normalize(self, a: Tensor) -> Tensor:
        return self.run.normalize(a)


def search_weight(score: Callable[[float], float], grid: list[float]) -> tuple[float, dict[float, float]]:
    """Alg. 1's test-time search: ``(argmax_w score(w), {w: score})``; ties go to the first."""
    scores = {float(w): float(score(float(w))) for w in grid}
    best = max(scores, key=lambda w: scores[w])
    return best, scores


def _build(run_cfg, policy, device: str):
    from vls.policies import load_policy
    from vls.steering import steer

    g = run_cfg.methods.gpc
    name = policy_name(g.partner, run_cfg.task)
    partner = cached(("policy", name, device), lambda: load_policy(name, device=device).eval())
    composed = ComposedPolicy(policy, partner, g.weight)

    def sample(policy_, cond, reward_fn, adapter, cfg, *, guidance_weight, generator, action_reward,
               obs, index):
        cond2 = torch.cat([cond, partner.encode(obs)], dim=-1)
        return steer(composed, cond2, reward_fn, adapter, cfg, guidance_weight=guidance_weight,
                     generator=generator, action_reward=action_reward)

    return sample


register_plugin("gpc", like="base", build=_build)
register_plugin("gpc-vls", like="vls", build=_build)

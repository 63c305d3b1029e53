"""ResVLA (paper 004, Eq. 5-11): sampling starts at a regressed low-frequency intent, not at noise.

The chunk ``x (T, D)`` (normalized actions) splits by the orthonormal DCT-II along time into its
lowest ``k`` modes ``x_S = P_k x`` and the orthogonal rest ``x_E = x - x_S`` (``nets.low_pass``:
``P_k = C_kᵀ C_k`` is an orthogonal projection). An anchor head regresses ``μ(c) ≈ x_S`` from
the frozen features (Eq. 10's semantic term); the source of the flow is ``p_0 = N(μ(c), σ²I)``
(Eq. 8) and a residual flow learns ``v ≈ x - x_0`` on ``x_t = (1 - t) x_0 + t x`` (Eq. 5, 9).

Written in the scaled residual ``w = (x - μ) / σ`` this is a standard rectified flow from
``N(0, I)`` (``w_t = t (x - μ)/σ + (1 - t) ε``), so ``AnchoredPolicy`` puts it behind the
``DenoisingPolicy`` interface with a flow schedule and ``unnormalize(w) = base.unnormalize(μ +
σ w)``: the one steering sampler integrates Eq. 11 from the anchor, and VLS's guidance, FK and
repulsion act on it unchanged. A reward gradient then reaches ``w`` scaled by σ and moves the
action by ``σ²`` times what it would move a policy sampled from noise (Eq. 3 adds ``λ∇_w R`` to
the velocity of ``w``): steering from the anchor is stiffer, and the tabletop preset's λ was
tuned for σ = 1. The action bounds of the steering config apply to ``μ + σ w`` (inside
``unnormalize``), not to ``w``. ``resvla`` samples with the plain sampler (Euler), ``resvla-vls``
with VLS; ``methods.resvla.num_steps`` sets the NFE.
"""

from __future__ import annotations

from dataclasses import replace

import torch
from torch import Tensor

from vls.methods.nets import FlowMLP, features, from_modes, load_head, mlp, module_state
from vls.methods.registry import cached, checkpoint_folder, register_plugin, with_chosen
from vls.policies.schedulers import FlowSchedule
from vls.steering.sampler import action_bound


class AnchorHead(torch.nn.Module):
    """``μ(c)``: features ``(B, F)`` -> the lowest ``k`` DCT coefficients ``(B, k, D)``, and the
    anchor chunk ``(B, T, D)`` they span (``anchor``)."""

    def __init__(self, cond_dim: int, horizon: int, action_dim: int, k: int, hidden: int = 256) -> None:
        super().__init__()
        self.horizon, self.action_dim, self.k = horizon, action_dim, k
        self.net = mlp([cond_dim, hidden, hidden, k * action_dim])

    def forward(self, c: Tensor) -> Tensor:
        return self.net(c).view(-1, self.k, self.action_dim)

    def anchor(self, c: Tensor) -> Tensor:
        return from_modes(self(c), self.horizon)


class AnchoredPolicy:
    """A flow ``DenoisingPolicy`` over ``w = (x - μ)/σ`` for one observation's anchor ``μ (1, T, D)``.

    ``bound (D,)`` (or None) clamps ``μ + σ w`` before the base policy's ``unnormalize``.
    """

    kind = "flow"

    def __init__(self, base, flow: FlowMLP, mu: Tensor, sigma: float, bound: Tensor | None) -> None:
        self.base, self.flow, self.mu, self.sigma, self.bound = base, flow, mu, float(sigma), bound
        self.horizon, self.action_dim = base.horizon, base.action_dim
        self.schedule = FlowSchedule()

    def actions_n(self, w: Tensor) -> Tensor:
        x = self.mu + self.sigma * w
        return x if self.bound is None else torch.maximum(torch.minimum(x, self.bound), -self.bound)

    def model_output(self, w: Tensor, time, cond: Tensor) -> Tensor:
        return self.flow(w, time, cond)

    def unnormalize(self, w: Tensor) -> Tensor:
        return self.base.unnormalize(self.actions_n(w))


def load_resvla(folder, device: str = "cpu"):
    """``(anchor head, residual flow, feature policy, meta config)`` from a ``resvla`` folder."""
    from vls.policies import load_policy

    meta, tensors = load_head(folder, "resvla")
    c = meta["config"]
    anchor = AnchorHead(c["cond_dim"], c["horizon"], c["action_dim"], c["k"], hidden=c["anchor_hidden"])
    anchor.load_state_dict(module_state(tensors, "anchor"))
    flow = FlowMLP(c["cond_dim"] + c["horizon"] * c["action_dim"], c["horizon"], c["action_dim"],
                   hidden=c["flow_hidden"])
    flow.load_state_dict(module_state(tensors, "flow"))
    for m in (anchor, flow):
        m.to(device).eval().requires_grad_(False)
    return anchor, flow, load_policy(meta["base_policy"], device=device), c


def _build(run_cfg, policy, device: str):
    from vls.steering import steer

    r = run_cfg.methods.resvla
    folder = checkpoint_folder(r.checkpoint, run_cfg.task)
    anchor, flow, base, c = cached(("resvla", str(folder), device), lambda: load_resvla(folder, device))

    def sample(policy_, cond, reward_fn, adapter, cfg, *, guidance_weight, generator, action_reward,
               obs, index):
        feat = features(base, obs)
        with torch.no_grad():
            mu = anchor.anchor(feat)
        bound = action_bound(cfg.clip_output, cfg, mu)
        pol = AnchoredPolicy(base, flow, mu, c["sigma"], bound)
        cfg2 = replace(cfg, clip_x0=None, clip_output=None, clip_gripper=None,
                       num_steps=r.num_steps or cfg.num_steps)
        res = steer(pol, torch.cat([feat, mu.flatten(1)], dim=-1), reward_fn, adapter, cfg2,
                    guidance_weight=guidance_weight, generator=generator, action_reward=action_reward)
        with torch.no_grad():
            dist = (base.normalize(res.chunk[None].float()) - mu).pow(2).mean().sqrt()
        return with_chosen(res, res.chunk, None, None, resvla_anchor_rms=float(dist))

    return sample


register_plugin("resvla", like="base", build=_build)
register_plugin("resvla-vls", like="vls", build=_build)

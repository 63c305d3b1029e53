"""FM-Steer (paper 002, supplement Sec. 7-8): value-guided candidate selection with a lite denoiser.

Two frozen second models read the frozen policy's observation features (``vls.methods.nets``):

* the *flow verifier* ``Q(q, A)`` (``QNet``), trained offline on the play data with the
  success reward by the Bellman error plus the calibrated conservative regularizer of Eq. 7-8
  (``bellman_target``, ``calibrated_regularizer``; training in ``vls.methods.train``);
* the *lite flow denoiser* (``FlowMLP``), a small velocity model of chunks given the newest
  observation.

``fm-steer`` (on its own, the frozen policy's plain sampler): every ``refresh`` chunks the
frozen policy proposes ``candidates`` chunks and Q picks the best; in between, the rest of the
chosen chunk is carried on. Either way the lite denoiser re-noises the chunk to flow time
``refine_from`` and integrates it to 1 on the newest observation (the cascade: the slow
proposer at a low rate, the cheap refiner at every chunk). ``vls-fm-select`` runs VLS (guidance,
FK, repulsion on B particles) and lets Q, in place of the reward program's argmax, pick the
particle; no refinement. The trace records ``fm_q_best``, ``fm_proposed``.
"""

from __future__ import annotations

from dataclasses import replace

import torch
from torch import Tensor

from vls.methods.nets import FlowMLP, QNet, features, load_head, module_state
from vls.methods.registry import cached, checkpoint_folder, register_plugin, with_chosen
from vls.steering.sampler import SteeringResult, action_bound


def bellman_target(reward: Tensor, done: Tensor, q_next: Tensor, gamma: float) -> Tensor:
    """``B^π Q̄ = r + γ (1 - done) Q̄(q', A')`` (Eq. 7's backup), all ``(B,)``."""
    return reward + gamma * (1.0 - done.float()) * q_next


def calibrated_regularizer(q_ood: Tensor, q_mu: Tensor, q_data: Tensor) -> Tensor:
    """Eq. 8: ``E[max(Q(q, A'), Q^μ(q, A'))] - E[Q(q, A)]`` for policy/OOD actions ``A'`` (``q_ood
    (B, M)``, ``q_mu (B, 1 or M)``: the behavior policy's value, here the demo's discounted return)
    and dataset actions (``q_data (B,)``)."""
    return torch.maximum(q_ood, q_mu.expand_as(q_ood)).mean() - q_data.mean()


def mc_return(steps_to_end: Tensor, n_exec: int, gamma: float) -> Tensor:
    """Discounted return of the success reward 1, received in the chunk that reaches the demo's
    end: ``γ^(chunks left - 1)`` for ``steps_to_end (B,)`` control steps left (>= 1)."""
    chunks_left = torch.div(steps_to_end - 1, n_exec, rounding_mode="floor")
    return gamma ** chunks_left.float()


def refine(lite: FlowMLP, chunk_n: Tensor, feat: Tensor, t0: float, steps: int,
           generator: torch.Generator) -> Tensor:
    """Re-noise ``chunk_n (1, T, D)`` to flow time ``t0`` and Euler-integrate the lite denoiser to 1."""
    if t0 >= 1.0:
        return chunk_n
    eps = torch.randn(chunk_n.shape, generator=generator, device=chunk_n.device, dtype=chunk_n.dtype)
    x = t0 * chunk_n + (1.0 - t0) * eps
    dt = (1.0 - t0) / steps
    with torch.no_grad():
        for i in range(steps):
            x = x + dt * lite(x, t0 + i * dt, feat)
    return x


def carry_on(chunk_n: Tensor, n_exec: int) -> Tensor:
    """The rest of a chunk ``(T, D)`` after ``n_exec`` executed actions, padded with its last."""
    rest = chunk_n[n_exec:]
    return torch.cat([rest, rest[-1:].expand(chunk_n.shape[0] - rest.shape[0], -1)], dim=0)


def load_fm_steer(folder, device: str = "cpu"):
    """``(q, lite, feature policy, meta config)`` from an ``fm-steer`` checkpoint folder."""
    from vls.policies import load_policy

    meta, tensors = load_head(folder, "fm-steer")
    c = meta["config"]
    q = QNet(c["cond_dim"], c["horizon"], c["action_dim"], hidden=c["q_hidden"])
    q.load_state_dict(module_state(tensors, "q"))
    lite = FlowMLP(c["cond_dim"], c["horizon"], c["action_dim"], hidden=c["lite_hidden"])
    lite.load_state_dict(module_state(tensors, "lite"))
    for m in (q, lite):
        m.to(device).eval().requires_grad_(False)
    return q, lite, load_policy(meta["base_policy"], device=device), c


def _build(run_cfg, policy, device: str, select_only: bool):
    from vls.steering import steer

    f = run_cfg.methods.fm_steer
    folder = checkpoint_folder(f.checkpoint, run_cfg.task)
    q, lite, base, _ = cached(("fm-steer", str(folder), device), lambda: load_fm_steer(folder, device))
    n_exec = run_cfg.action_steps or policy.n_action_steps
    state: dict[str, Tensor | None] = {"prev": None}

    def q_values(feat: Tensor, particles: Tensor) -> Tensor:
        with torch.no_grad():
            return q(feat, base.normalize(particles.float()))

    def select(policy_, cond, reward_fn, adapter, cfg, *, guidance_weight, generator, action_reward,
               obs, index):
        res = steer(policy_, cond, reward_fn, adapter, cfg, guidance_weight=guidance_weight,
                    generator=generator, action_reward=action_reward)
        qv = q_values(features(base, obs), res.particles)
        best = int(torch.argmax(torch.nan_to_num(qv, nan=float("-inf"))))
        res = replace(res, best_index=best, chunk=res.particles[best].detach())
        return with_chosen(res, res.chunk, None, None, fm_q_best=float(qv[best]), fm_proposed=1.0)

    def alone(policy_, cond, reward_fn, adapter, cfg, *, guidance_weight, generator, action_reward,
              obs, index):
        feat = features(base, obs)
        if index == 0:
            state["prev"] = None
        if state["prev"] is None or index % f.refresh == 0:
            cand = replace(cfg, batch_size=f.candidates, select="sample")
            res = steer(policy_, cond, None, None, cand, guidance_weight=guidance_weight,
                        generator=generator)
            qv = q_values(feat, res.particles)
            best = int(torch.argmax(torch.nan_to_num(qv, nan=float("-inf"))))
            chosen = base.normalize(res.particles[best][None].float())
            q_best, proposed = float(qv[best]), 1.0
            res = replace(res, best_index=best)
        else:
            chosen = carry_on(state["prev"], n_exec)[None]
            q_best, proposed = float(q_values(feat, base.unnormalize(chosen))[0]), 0.0
            res = _single(base.unnormalize(chosen)[0], cfg.num_steps)
        x = refine(lite, chosen, feat, f.refine_from, f.lite_steps, generator)
        bound = action_bound(cfg.clip_output, cfg, x)
        if bound is not None:
            x = x.clamp(-bound, bound)
        state["prev"] = x[0].detach()
        with torch.no_grad():
            chunk = base.unnormalize(x)[0]
        return with_chosen(res, chunk, adapter, reward_fn, action_reward, fm_q_best=q_best,
                           fm_proposed=proposed)

    return select if select_only else alone


def _single(chunk: Tensor, n_steps: int) -> SteeringResult:
    """A one-particle result for a chunk the proposer did not sample (a carried-on chunk)."""
    from vls.steering.sampler import TRACE_KEYS

    nan = torch.full((1,), float("nan"))
    trace = {k: torch.zeros(n_steps) for k in TRACE_KEYS}
    trace["guidance_disabled"], trace["num_resamples"] = torch.tensor(False), torch.tensor(0)
    return SteeringResult(chunk=chunk.detach(), particles=chunk[None].detach(), best_index=0,
                          rewards=nan, stage_rewards=nan.clone(), weights=torch.ones(1), traj=None,
                          trace=trace)


register_plugin("fm-steer", like="base", build=lambda r, p, d: _build(r, p, d, select_only=False))
register_plugin("vls-fm-select", like="vls", build=lambda r, p, d: _build(r, p, d, select_only=True))

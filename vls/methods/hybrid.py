"""HybridVLA's collaborative action ensemble (paper 001, Sec. 3.3, App. C.2 / Table 4).

Beside the frozen diffusion policy an autoregressive head (``vls.methods.nets.ARHead``: the
chunk's normalized values in uniform bins, ``T·D`` tokens read time-major, greedy decoding)
predicts the same chunk from the same frozen features. Its *mean token confidence* ``c`` (the
mean, over the chunk's tokens, of the probability of the chosen bin) gates the ensemble:

    a = (a_ar + a_diffusion) / 2   if c > θ        (θ = 0.96 in the paper)
    a = a_diffusion                otherwise

in environment units. ``hybrid`` gates the plain diffusion chunk (``base``'s sampler);
``hybrid-vls`` gates the VLS-steered chunk. The AR head never sees the instruction, so where it
is confident about *another* target than the steered one, the average lands between the two
(see the experiment's notes). The trace records ``hybrid_confidence`` and ``hybrid_ensembled``.
"""

from __future__ import annotations

import torch

from vls.methods.nets import ARHead, features, load_head, module_state
from vls.methods.registry import cached, checkpoint_folder, register_plugin, with_chosen


def ensemble_gate(confidence: float, threshold: float) -> bool:
    """Whether the chunk ensembles: the mean confidence *exceeds* θ (equal is not enough)."""
    return float(confidence) > float(threshold)


def ensemble(a_diffusion: torch.Tensor, a_ar: torch.Tensor, confidence: float, threshold: float) -> torch.Tensor:
    """The executed chunk ``(T, D)``: the average when ``ensemble_gate``, else the diffusion chunk."""
    if ensemble_gate(confidence, threshold):
        return 0.5 * (a_diffusion + a_ar.to(a_diffusion.dtype))
    return a_diffusion


def load_ar_head(folder, device: str = "cpu"):
    """``(head, feature policy)`` from a ``hybrid-ar`` checkpoint folder."""
    from vls.policies import load_policy

    meta, tensors = load_head(folder, "hybrid-ar")
    c = meta["config"]
    head = ARHead(c["cond_dim"], c["horizon"], c["action_dim"], bins=c["bins"], hidden=c["hidden"],
                  bound=c["bound"])
    head.load_state_dict(module_state(tensors, "head"))
    head.to(device).eval().requires_grad_(False)
    base = load_policy(meta["base_policy"], device=device)
    return head, base


def _build(run_cfg, policy, device: str):
    from vls.steering import steer

    h = run_cfg.methods.hybrid
    folder = checkpoint_folder(h.checkpoint, run_cfg.task)
    head, base = cached(("hybrid", str(folder), device), lambda: load_ar_head(folder, device))
    if (head.horizon, head.action_dim) != (policy.horizon, policy.action_dim):
        raise ValueError(f"the AR head predicts {head.horizon}x{head.action_dim} chunks, the policy "
                         f"{policy.horizon}x{policy.action_dim}")

    def sample(policy_, cond, reward_fn, adapter, cfg, *, guidance_weight, generator, action_reward,
               obs, index):
        res = steer(policy_, cond, reward_fn, adapter, cfg, guidance_weight=guidance_weight,
                    generator=generator, action_reward=action_reward)
        ar_n, conf = head.decode(features(base, obs))
        c = float(conf.mean())
        with torch.no_grad():
            a_ar = base.unnormalize(ar_n)[0]
        chunk = ensemble(res.chunk, a_ar, c, h.threshold)
        return with_chosen(res, chunk, adapter, reward_fn, action_reward, hybrid_confidence=c,
                           hybrid_ensembled=float(ensemble_gate(c, h.threshold)))

    return sample


register_plugin("hybrid", like="base", build=_build)
register_plugin("hybrid-vls", like="vls", build=_build)

"""The small second models of the plug-ins, their checkpoints, and the frozen features they read.

Every second model here reads the *frozen* base policy's observation features (the global
vector of ``policy.encode(obs)``, ``features``), as HybridVLA's AR head, FM-Steer's verifier and
ResVLA's anchor read a shared backbone, and works on chunks in that policy's normalized action
space (``policy.normalize``). A checkpoint is a folder with ``model.safetensors`` (tensors
only) and ``config.json`` (``{"format": "vls-method-head", "kind", "base_policy", "config"}``);
``base_policy`` names the frozen policy whose features and normalizer it was trained on, and
the plug-in loads that one for its features, whatever policy the run samples from.

Shapes: features ``(B, F)``; chunks ``(B, T, D)``; flat chunks ``(B, T·D)``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file
from torch import Tensor, nn

FORMAT = "vls-method-head"


# ------------------------------------------------------------------------------ features
def features(policy, obs) -> Tensor:
    """Frozen observation features ``(B, cond_dim)``: the global vector of ``policy.encode``."""
    with torch.no_grad():
        return policy.encode(obs)[:, : policy.cfg.cond_dim]


# ------------------------------------------------------------------------------ DCT
def dct_basis(T: int) -> Tensor:
    """Orthonormal DCT-II basis ``(T, T)``: row j is frequency j (row 0 constant), ``C Cᵀ = I``."""
    n = torch.arange(T, dtype=torch.float64)
    j = n[:, None]
    C = torch.cos(math.pi * (n[None, :] + 0.5) * j / T) * math.sqrt(2.0 / T)
    C[0] /= math.sqrt(2.0)
    return C.float()


def low_modes(x: Tensor, k: int) -> Tensor:
    """The lowest ``k`` DCT coefficients along time of ``x (B, T, D)`` -> ``(B, k, D)``."""
    C = dct_basis(x.shape[-2]).to(x)
    return torch.einsum("jt,btd->bjd", C[:k], x)


def from_modes(coeffs: Tensor, T: int) -> Tensor:
    """``(B, k, D)`` low DCT coefficients -> the chunk ``(B, T, D)`` they span."""
    C = dct_basis(T).to(coeffs)
    return torch.einsum("jt,bjd->btd", C[: coeffs.shape[-2]], coeffs)


def low_pass(x: Tensor, k: int) -> Tensor:
    """Projection of ``x (B, T, D)`` onto the span of the lowest ``k`` modes (ResVLA's S)."""
    return from_modes(low_modes(x, k), x.shape[-2])


# ------------------------------------------------------------------------------ networks
def mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.SiLU())
    return nn.Sequential(*layers)


def time_embedding(t: Tensor, dim: int = 32) -> Tensor:
    """Sinusoidal embedding of flow times ``t (B,)`` in [0, 1] -> ``(B, dim)``."""
    half = dim // 2
    freqs = torch.exp(torch.arange(half, dtype=torch.float32, device=t.device) * (-math.log(1000.0) / half))
    a = 100.0 * t.float()[:, None] * freqs[None]
    return torch.cat([a.sin(), a.cos()], dim=-1)


class FlowMLP(nn.Module):
    """Velocity net ``v(x_t (B, T, D), t, c (B, C)) -> (B, T, D)`` on flattened chunks (flow
    time t: 0 noise -> 1 action, as ``vls.policies.schedulers``)."""

    def __init__(self, cond_dim: int, horizon: int, action_dim: int, hidden: int = 512) -> None:
        super().__init__()
        self.horizon, self.action_dim = horizon, action_dim
        n = horizon * action_dim
        self.net = mlp([n + cond_dim + 32, hidden, hidden, hidden, n])

    def forward(self, x: Tensor, t: Tensor | float, c: Tensor) -> Tensor:
        B = x.shape[0]
        t = torch.as_tensor(t, dtype=torch.float32, device=x.device)
        t = t.expand(B) if t.dim() == 0 else t
        c = c.expand(B, -1) if c.shape[0] == 1 else c
        h = torch.cat([x.flatten(1), c, time_embedding(t)], dim=-1)
        return self.net(h).view(B, self.horizon, self.action_dim)


class QNet(nn.Module):
    """FM-Steer's flow verifier: ``Q(q (B, F), A (B, T, D)) -> (B,)``."""

    def __init__(self, cond_dim: int, horizon: int, action_dim: int, hidden: int = 256) -> None:
        super().__init__()
        self.net = mlp([cond_dim + horizon * action_dim, hidden, hidden, 1])

    def forward(self, q: Tensor, a: Tensor) -> Tensor:
        q = q.expand(a.shape[0], -1) if q.shape[0] == 1 else q
        return self.net(torch.cat([q, a.flatten(1)], dim=-1)).squeeze(-1)


class ARHead(nn.Module):
    """Autoregressive action head over discretized actions (HybridVLA's AR branch).

    Each normalized value of the chunk ``(T, D)`` falls in one of ``bins`` uniform bins on
    ``[-bound, bound]``: ``T·D`` tokens. A GRU conditioned on the frozen features runs over the
    ``T`` time steps; at step τ it reads the ``D`` tokens of step τ-1 and predicts the ``D``
    tokens of step τ (autoregressive over time, factorized over the dimensions of one step).
    """

    def __init__(self, cond_dim: int, horizon: int, action_dim: int, bins: int = 128,
                 hidden: int = 256, bound: float = 1.0) -> None:
        super().__init__()
        self.horizon, self.action_dim, self.bins, self.bound = horizon, action_dim, bins, bound
        self.tok = nn.Embedding(action_dim * (bins + 1), hidden)  # per dimension; bin `bins` = start
        self.pos = nn.Embedding(horizon, hidden)
        self.init = nn.Linear(cond_dim, hidden)
        self.ctx = nn.Linear(cond_dim, hidden)
        self.gru = nn.GRU(hidden, hidden, batch_first=True)
        self.out = nn.Linear(hidden, action_dim * bins)

    def tokenize(self, a: Tensor) -> Tensor:
        """``(B, T, D)`` normalized -> bin indices ``(B, T, D)`` long."""
        u = (a.clamp(-self.bound, self.bound) + self.bound) / (2 * self.bound)
        return (u * self.bins).long().clamp(0, self.bins - 1)

    def detokenize(self, tokens: Tensor) -> Tensor:
        """Bin indices ``(B, T, D)`` -> bin centres ``(B, T, D)``, normalized units."""
        return (tokens.float() + 0.5) / self.bins * 2 * self.bound - self.bound

    def _embed(self, prev: Tensor) -> Tensor:
        """Tokens ``(B, L, D)`` -> summed per-dimension embeddings ``(B, L, H)``."""
        offset = torch.arange(self.action_dim, device=prev.device) * (self.bins + 1)
        return self.tok(prev + offset).sum(dim=-2)

    def logits(self, c: Tensor, tokens: Tensor) -> Tensor:
        """Teacher-forced logits ``(B, T, D, bins)`` for target ``tokens (B, T, D)``."""
        B, T, D = tokens.shape
        start = torch.full((B, 1, D), self.bins, dtype=torch.long, device=tokens.device)
        inp = self._embed(torch.cat([start, tokens[:, :-1]], dim=1)) + self.pos.weight[None, :T] + self.ctx(c)[:, None]
        h, _ = self.gru(inp, self.init(c)[None])
        return self.out(h).view(B, T, D, self.bins)

    @torch.no_grad()
    def decode(self, c: Tensor) -> tuple[Tensor, Tensor]:
        """Greedy decoding: ``(chunk (B, T, D) normalized, confidences (B, T·D))``, where a
        token's confidence is the probability the head gave the bin it chose."""
        B = c.shape[0]
        h = self.init(c)[None]
        ctx = self.ctx(c)
        prev = torch.full((B, 1, self.action_dim), self.bins, dtype=torch.long, device=c.device)
        toks, confs = [], []
        for j in range(self.horizon):
            x = self._embed(prev)[:, 0] + self.pos.weight[j] + ctx
            o, h = self.gru(x[:, None], h)
            p = torch.softmax(self.out(o[:, 0]).view(B, self.action_dim, self.bins), dim=-1)
            conf, tok = p.max(dim=-1)
            toks.append(tok)
            confs.append(conf)
            prev = tok[:, None]
        return self.detokenize(torch.stack(toks, 1)), torch.stack(confs, 1).flatten(1)


# ------------------------------------------------------------------------------ checkpoints
def save_head(out_dir: str | Path, kind: str, base_policy: str, config: dict,
              modules: dict[str, nn.Module], extra: dict[str, Tensor] | None = None,
              provenance: dict | None = None) -> Path:
    """Write ``modules`` (prefixed ``name.``) and ``extra`` tensors plus the JSON config."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {f"{n}.{k}": v.detach().cpu().contiguous() for n, m in modules.items()
               for k, v in m.state_dict().items()}
    tensors.update({k: v.detach().cpu().contiguous() for k, v in (extra or {}).items()})
    save_file(tensors, str(out / "model.safetensors"), metadata={"format": FORMAT, "kind": kind})
    (out / "config.json").write_text(json.dumps(
        {"format": FORMAT, "kind": kind, "base_policy": base_policy, "config": config}, indent=2) + "\n")
    if provenance is not None:
        (out / "provenance.json").write_text(json.dumps(provenance, indent=2, default=str) + "\n")
    return out


def load_head(folder: str | Path, kind: str) -> tuple[dict, dict[str, Tensor]]:
    """``(meta, tensors)`` of a head checkpoint; raises ``ValueError`` when it is another kind."""
    folder = Path(folder)
    meta = json.loads((folder / "config.json").read_text())
    if meta.get("format") != FORMAT or meta.get("kind") != kind:
        raise ValueError(f"{folder} holds a {meta.get('kind')!r} checkpoint ({meta.get('format')}), "
                         f"expected {kind!r}; train one with `python -m vls.methods.train {kind}`")
    return meta, load_file(str(folder / "model.safetensors"))


def module_state(tensors: dict[str, Tensor], name: str) -> dict[str, Tensor]:
    p = name + "."
    return {k[len(p):]: v for k, v in tensors.items() if k.startswith(p)}

"""Temporal 1-D convolutional U-Net for action chunks, in the style of Diffusion Policy.

The network maps a noisy chunk ``x (B, T, D)``, a scalar denoising time per sample and a
conditioning vector to an output of the same shape as ``x`` (ε for diffusion, velocity for flow).
Every residual block is two ``Conv1d -> GroupNorm -> activation`` layers along the time axis, with
FiLM modulation (per-channel scale and shift) computed from the conditioning vector
concatenated with a sinusoidal embedding of the denoising time.

With ``token_dim > 0`` the bottleneck features also cross-attend to per-object tokens from the
observation encoder (``SlotCrossAttention``): the noisy chunk can be compared with every object,
which is what lets a policy trained on play data commit to one object per chunk.

The activation is Mish (as in Diffusion Policy) or SiLU (``activation="silu"``): the same
shape of curve, and on these CPUs SiLU's kernel is ~4x faster, which makes a training step
~15% cheaper.

The temporal length is halved after every level but the last, so ``T`` must be divisible by
``2 ** (len(down_dims) - 1)`` (T = 16 with three levels: 16 -> 8 -> 4).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

ACTIVATIONS = {"mish": nn.Mish, "silu": nn.SiLU}


def activation_layer(name: str) -> nn.Module:
    """A fresh activation module by name (a key of ``ACTIVATIONS``)."""
    if name not in ACTIVATIONS:
        raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, got {name!r}")
    return ACTIVATIONS[name]()


class SinusoidalEmbedding(nn.Module):
    """``time (B,)`` float -> ``(B, dim)`` sin/cos features over log-spaced frequencies."""

    def __init__(self, dim: int, max_period: float = 10_000.0) -> None:
        super().__init__()
        if dim % 2:
            raise ValueError(f"embedding dim must be even, got {dim}")
        half = dim // 2
        freqs = torch.exp(-math.log(max_period) * torch.arange(half, dtype=torch.float32) / half)
        self.register_buffer("freqs", freqs, persistent=False)

    def forward(self, time: Tensor) -> Tensor:
        angles = time.float()[:, None] * self.freqs[None, :]
        return torch.cat([angles.sin(), angles.cos()], dim=-1)


class ConvNormAct(nn.Sequential):
    """``(B, C_in, T) -> (B, C_out, T)``: same-length Conv1d, GroupNorm, activation."""

    def __init__(self, c_in: int, c_out: int, kernel_size: int, n_groups: int, activation: str) -> None:
        super().__init__(
            nn.Conv1d(c_in, c_out, kernel_size, padding=kernel_size // 2),
            nn.GroupNorm(n_groups, c_out),
            activation_layer(activation),
        )


class FiLMResidualBlock(nn.Module):
    """Residual block ``(B, C_in, T), cond (B, E) -> (B, C_out, T)`` with FiLM after conv 1."""

    def __init__(self, c_in: int, c_out: int, cond_dim: int, kernel_size: int, n_groups: int,
                 activation: str):
        super().__init__()
        self.conv1 = ConvNormAct(c_in, c_out, kernel_size, n_groups, activation)
        self.conv2 = ConvNormAct(c_out, c_out, kernel_size, n_groups, activation)
        self.film = nn.Sequential(activation_layer(activation), nn.Linear(cond_dim, 2 * c_out))
        self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

    def forward(self, x: Tensor, cond: Tensor) -> Tensor:
        h = self.conv1(x)
        scale, shift = self.film(cond).unsqueeze(-1).chunk(2, dim=1)
        h = self.conv2(h * (1 + scale) + shift)
        return h + self.skip(x)


class SlotCrossAttention(nn.Module):
    """``h (B, C, T)`` attends to object tokens ``(B, S, E)`` (``valid (B, S)``); residual add.

    Rows without any valid token get no update.
    """

    def __init__(self, channels: int, token_dim: int, num_heads: int = 4) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(channels)
        self.attn = nn.MultiheadAttention(channels, num_heads, kdim=token_dim, vdim=token_dim,
                                          batch_first=True)

    def forward(self, h: Tensor, tokens: Tensor, valid: Tensor) -> Tensor:
        S = tokens.shape[1]
        any_valid = valid.any(dim=1, keepdim=True)  # (B, 1)
        key_mask = ~(valid | (~any_valid & (torch.arange(S, device=h.device) == 0)))
        q = self.norm(h.transpose(1, 2))
        a, _ = self.attn(q, tokens, tokens, key_padding_mask=key_mask, need_weights=False)
        a = a * any_valid[..., None].to(a.dtype)
        return h + a.transpose(1, 2)


class TemporalUNet(nn.Module):
    """Conditional 1-D U-Net: ``x (B, T, D), time (B,), cond (B, C) -> (B, T, D)``.

    action_dim: D, channels of the chunk.
    cond_dim: C, size of the observation embedding.
    down_dims: channels per level; the last level is the bottleneck.
    time_embed_dim: size of the sinusoidal time features (then an MLP of 4x that width).
    token_dim: size of object tokens for cross-attention at the bottleneck (0 = none).
    activation: "mish" or "silu" (``ACTIVATIONS``).
    """

    def __init__(
        self, action_dim: int, cond_dim: int, down_dims: tuple[int, ...] = (64, 128, 256),
        kernel_size: int = 5, n_groups: int = 8, time_embed_dim: int = 64, token_dim: int = 0,
        activation: str = "mish",
    ) -> None:
        super().__init__()
        if not down_dims:
            raise ValueError("down_dims must name at least one level")
        for c in down_dims:
            if c % n_groups:
                raise ValueError(f"every entry of down_dims must be divisible by n_groups={n_groups}, got {c}")
        self.down_levels = len(down_dims)
        self.time_embed = nn.Sequential(
            SinusoidalEmbedding(time_embed_dim),
            nn.Linear(time_embed_dim, 4 * time_embed_dim),
            activation_layer(activation),
            nn.Linear(4 * time_embed_dim, time_embed_dim),
        )
        film_dim = time_embed_dim + cond_dim
        block = lambda a, b: FiLMResidualBlock(a, b, film_dim, kernel_size, n_groups, activation)  # noqa: E731

        dims = [action_dim, *down_dims]
        self.down = nn.ModuleList()
        for i, (c_in, c_out) in enumerate(zip(dims[:-1], dims[1:], strict=True)):
            last = i == len(down_dims) - 1
            self.down.append(nn.ModuleList([
                block(c_in, c_out), block(c_out, c_out),
                nn.Identity() if last else nn.Conv1d(c_out, c_out, 3, stride=2, padding=1),
            ]))
        mid = down_dims[-1]
        self.mid = nn.ModuleList([block(mid, mid), block(mid, mid)])
        self.cross = SlotCrossAttention(mid, token_dim) if token_dim else None
        self.up = nn.ModuleList()
        for c_skip, c_out in zip(reversed(down_dims[1:]), reversed(down_dims[:-1]), strict=True):
            self.up.append(nn.ModuleList([
                block(2 * c_skip, c_out), block(c_out, c_out),
                nn.ConvTranspose1d(c_out, c_out, 4, stride=2, padding=1),
            ]))
        self.head = nn.Sequential(
            ConvNormAct(down_dims[0], down_dims[0], kernel_size, n_groups, activation),
            nn.Conv1d(down_dims[0], action_dim, 1),
        )

    def forward(
        self, x: Tensor, time: Tensor, cond: Tensor, tokens: Tensor | None = None,
        valid: Tensor | None = None,
    ) -> Tensor:
        """``tokens (1 or B, S, E)``, ``valid (1 or B, S)``: object tokens (needed when
        ``token_dim > 0``)."""
        B, T, _ = x.shape
        factor = 2 ** (self.down_levels - 1)
        if T % factor:
            raise ValueError(f"horizon T={T} must be divisible by {factor} for {self.down_levels} U-Net levels")
        if time.dim() == 0:
            time = time.expand(B)
        if cond.shape[0] == 1 and B > 1:
            cond = cond.expand(B, -1)
        film = torch.cat([self.time_embed(time.to(x.dtype)), cond], dim=-1)

        h = x.transpose(1, 2)  # (B, D, T)
        skips = []
        for block1, block2, downsample in self.down:
            h = block2(block1(h, film), film)
            skips.append(h)
            h = downsample(h)
        if self.cross is not None:
            if tokens is None or valid is None:
                raise ValueError("this U-Net attends to object tokens: pass tokens and valid")
            if tokens.shape[0] == 1 and B > 1:
                tokens, valid = tokens.expand(B, -1, -1), valid.expand(B, -1)
            h = self.cross(h, tokens, valid)
        for block in self.mid:
            h = block(h, film)
        # Each up level concatenates the skip of the resolution it starts at (bottleneck first);
        # as in Diffusion Policy the full-resolution skip of level 0 is not used.
        for block1, block2, upsample in self.up:
            h = block2(block1(torch.cat([h, skips.pop()], dim=1), film), film)
            h = upsample(h)
        return self.head(h).transpose(1, 2)

"""Observation encoder: proprioception plus a permutation-invariant set of object slots.

The base policies see only the simulator state (``docs/INTERFACES.md``): ``qpos (7,)``,
``gripper (1,)``, ``ee_pos (3,)``, ``objects (S, 4)`` rows ``[x, y, z, kind]`` and
``object_mask (S,)``. Slots are encoded one by one (absolute position, position relative to the
end effector, one-hot kind, proprioception) and mixed by one layer of masked self-attention so
each slot knows its neighbours. The set is then summarized two ways:

* masked max and mean pooling over the slot features, and
* the filled slots in a canonical order (by kind, then y, then x), each as its exact coordinates
  plus a few learned features, concatenated with zeros for empty slots. Sorting makes the result
  independent of the slot order while keeping every object's coordinates disentangled, which a
  multimodal policy needs to commit to *one* object.

Besides this global vector the encoder returns one token per filled slot; the U-Net attends to
them from its bottleneck (``vls.policies.unet.SlotCrossAttention``), so a noisy chunk can be
compared with each object directly, which is how a multimodal policy learns which object the
chunk is heading for. Empty slots never influence the result and the output does not depend
on slot order, so distractors can fill any free slot. Inputs are already normalized (``vls.policies.normalizer``);
no instruction is encoded.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from vls.policies.unet import activation_layer


class _Empty(nn.Module):
    def forward(self, x: Tensor) -> Tensor:
        return x[..., :0]


class ObsEncoder(nn.Module):
    """``proprio (B, P), slots_xyz (B, S, 3), slots_rel (B, S, 3), kinds (B, S) long,
    mask (B, S) -> (B, out_dim)``.

    proprio_dim: P (11 = qpos 7 + gripper 1 + ee_pos 3).
    num_kinds: object categories (0 cube, 1 plate, 2 other).
    hidden: width of the slot and proprio MLPs and of the attention layer.
    max_slots: S; slot_features: learned features per slot in the ordered summary.
    token_dim: size of the per-slot tokens returned for the denoiser's cross-attention.
    activation: "mish" or "silu" (``vls.policies.unet.ACTIVATIONS``).
    """

    def __init__(
        self, proprio_dim: int = 11, num_kinds: int = 3, hidden: int = 128, out_dim: int = 128,
        num_heads: int = 4, max_slots: int = 6, slot_features: int = 16, token_dim: int = 0,
        activation: str = "mish",
    ) -> None:
        super().__init__()
        if hidden % num_heads:
            raise ValueError(f"hidden={hidden} must be divisible by num_heads={num_heads}")
        self.num_kinds = num_kinds
        self.proprio = nn.Sequential(
            nn.Linear(proprio_dim, hidden), activation_layer(activation), nn.Linear(hidden, hidden),
        )
        self.slot = nn.Sequential(
            nn.Linear(6 + num_kinds + hidden, hidden), activation_layer(activation), nn.Linear(hidden, hidden),
        )
        self.attn = nn.MultiheadAttention(hidden, num_heads, batch_first=True)
        self.attn_norm = nn.LayerNorm(hidden)
        self.slot_mlp = nn.Sequential(nn.Linear(hidden, hidden), activation_layer(activation), nn.Linear(hidden, hidden))
        self.slot_out = nn.Linear(hidden, slot_features)
        self.max_slots = max_slots
        self.token = nn.Linear(6 + hidden, token_dim) if token_dim else _Empty()
        ordered = max_slots * (6 + slot_features)
        self.out = nn.Sequential(
            nn.Linear(3 * hidden + ordered, out_dim), activation_layer(activation), nn.Linear(out_dim, out_dim),
        )

    def forward(
        self, proprio: Tensor, slots_xyz: Tensor, slots_rel: Tensor, kinds: Tensor, mask: Tensor,
    ) -> tuple[Tensor, Tensor, Tensor]:
        """Returns ``(global (B, out_dim), tokens (B, S, token_dim), valid (B, S) bool)``; the
        per-slot tokens let the denoiser attend to single objects (``token_dim = 0``: empty)."""
        B, S, _ = slots_xyz.shape
        if S != self.max_slots:
            raise ValueError(f"expected {self.max_slots} object slots, got {S}")
        valid = mask > 0.5  # (B, S)
        p = self.proprio(proprio)  # (B, H)
        onehot = nn.functional.one_hot(kinds.long().clamp(0, self.num_kinds - 1), self.num_kinds)
        feats = torch.cat(
            [slots_xyz, slots_rel, onehot.to(slots_xyz.dtype), p[:, None, :].expand(B, S, -1)], dim=-1,
        )
        h = self.slot(feats)  # (B, S, H)
        # A scene with no objects still needs one key for attention; an all-empty row attends to
        # itself and is masked out of the pooling below.
        any_valid = valid.any(dim=1, keepdim=True)
        key_mask = ~(valid | (~any_valid & (torch.arange(S, device=h.device) == 0)))
        a, _ = self.attn(h, h, h, key_padding_mask=key_mask, need_weights=False)
        h = self.attn_norm(h + a)
        h = h + self.slot_mlp(h)

        m = valid[..., None].to(h.dtype)
        neg = torch.finfo(h.dtype).min
        hmax = torch.where(valid[..., None], h, torch.full_like(h, neg)).amax(dim=1)
        hmax = torch.where(any_valid, hmax, torch.zeros_like(hmax))
        hmean = (h * m).sum(dim=1) / m.sum(dim=1).clamp_min(1.0)
        # canonical order: filled slots first, by kind, then y, then x (ties are measure zero)
        key = (~valid).to(h.dtype) * 1e6 + kinds.to(h.dtype) * 1e3 + slots_xyz[..., 1] + 1e-3 * slots_xyz[..., 0]
        order = key.argsort(dim=1, stable=True)  # (B, S)
        per_slot = torch.cat([slots_xyz, slots_rel, self.slot_out(h)], dim=-1) * m
        ordered = per_slot.gather(1, order[..., None].expand_as(per_slot)).flatten(1)
        glob = self.out(torch.cat([p, hmax, hmean, ordered], dim=-1))
        tokens = self.token(torch.cat([slots_xyz, slots_rel, h], dim=-1)) * m
        return glob, tokens, valid

"""Observation encoder: proprioception plus a permutation-invariant set of object slots.

The base policies see only the simulator state (``docs/INTERFACES.md``): ``qpos (7,)``,
``gripper (1,)``, ``ee_pos (3,)``, ``objects (S, 4)`` rows ``[x, y, z, kind]`` and
``object_mask (S,)``. Slots are encoded one by one (absolute position, position relative to the
end effector, one-hot kind), mixed by one layer of masked self-attention so each slot knows its
neighbours, and pooled three ways: attention with a query computed from the proprioception
(so the slot the arm is heading for can pass its exact coordinates on), a masked max and a
masked mean. Empty slots never influence the result and the output does not depend on slot
order, so distractors can fill any free slot.

Inputs here are already normalized (``vls.policies.normalizer``); no instruction is encoded.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class ObsEncoder(nn.Module):
    """``proprio (B, P), slots_xyz (B, S, 3), slots_rel (B, S, 3), kinds (B, S) long,
    mask (B, S) -> (B, out_dim)``.

    proprio_dim: P (11 = qpos 7 + gripper 1 + ee_pos 3).
    num_kinds: object categories (0 cube, 1 plate, 2 other).
    hidden: width of the slot and proprio MLPs and of the attention layer.
    """

    def __init__(
        self, proprio_dim: int = 11, num_kinds: int = 3, hidden: int = 128, out_dim: int = 128,
        num_heads: int = 4,
    ) -> None:
        super().__init__()
        if hidden % num_heads:
            raise ValueError(f"hidden={hidden} must be divisible by num_heads={num_heads}")
        self.num_kinds = num_kinds
        self.proprio = nn.Sequential(
            nn.Linear(proprio_dim, hidden), nn.Mish(), nn.Linear(hidden, hidden),
        )
        self.slot = nn.Sequential(
            nn.Linear(6 + num_kinds + hidden, hidden), nn.Mish(), nn.Linear(hidden, hidden),
        )
        self.attn = nn.MultiheadAttention(hidden, num_heads, batch_first=True)
        self.attn_norm = nn.LayerNorm(hidden)
        self.slot_mlp = nn.Sequential(nn.Linear(hidden, hidden), nn.Mish(), nn.Linear(hidden, hidden))
        self.pool_query = nn.Linear(hidden, hidden)
        self.pool_attn = nn.MultiheadAttention(hidden, num_heads, batch_first=True)
        self.out = nn.Sequential(nn.Linear(4 * hidden, out_dim), nn.Mish(), nn.Linear(out_dim, out_dim))

    def forward(
        self, proprio: Tensor, slots_xyz: Tensor, slots_rel: Tensor, kinds: Tensor, mask: Tensor,
    ) -> Tensor:
        B, S, _ = slots_xyz.shape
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
        hq, _ = self.pool_attn(self.pool_query(p)[:, None, :], h, h, key_padding_mask=key_mask,
                               need_weights=False)
        hq = torch.where(any_valid, hq[:, 0], torch.zeros_like(hmean))
        return self.out(torch.cat([p, hq, hmax, hmean], dim=-1))

"""What the diffusion and the flow policy share: normalizer, observation encoder, U-Net.

``ChunkPolicy`` is an ``nn.Module`` that implements ``vls.policies.base.DenoisingPolicy``
except for the kind-specific parts (``model_output``'s time handling, the training loss and the
default sampler), which ``DiffusionPolicy`` and ``FlowPolicy`` add. Policy classes register by
kind with ``@register_policy("name")`` (a plain dict, ``POLICIES``); ``make_policy(cfg)`` builds
the one ``cfg.kind`` names.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch
from torch import Tensor, nn

from vls.policies.config import OBS_KEYS, PROPRIO_KEYS, PolicyConfig
from vls.policies.normalizer import Normalizer
from vls.policies.obs_encoder import ObsEncoder
from vls.policies.unet import TemporalUNet


def _as_tensor(value, device: torch.device) -> Tensor:
    if isinstance(value, Tensor):
        return value.to(device=device, dtype=torch.float32)
    return torch.as_tensor(np.asarray(value, dtype=np.float32), device=device)


class ChunkPolicy(nn.Module):
    """Shared body of the base policies. Subclasses set ``kind`` and ``schedule``.

    Shapes: observations as in ``PolicyConfig.obs_shapes()`` (optionally with a leading batch
    axis), chunks ``(B, T, D)`` with ``T = horizon``, ``D = action_dim``.
    """

    kind: str

    def __init__(self, cfg: PolicyConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.horizon = cfg.horizon
        self.action_dim = cfg.action_dim
        self.n_action_steps = cfg.n_action_steps
        self.normalizer = Normalizer(cfg)
        self.obs_encoder = ObsEncoder(
            cfg.proprio_dim, cfg.num_kinds, cfg.obs_hidden, cfg.cond_dim, max_slots=cfg.max_objects,
            token_dim=cfg.token_dim, activation=cfg.activation,
        )
        self.net = TemporalUNet(
            cfg.action_dim, cfg.cond_dim, tuple(cfg.down_dims), cfg.kernel_size, cfg.n_groups,
            cfg.time_embed_dim, cfg.token_dim, cfg.activation,
        )

    @property
    def device(self) -> torch.device:
        return self.normalizer.action_low.device

    # -- observations -------------------------------------------------------------------------
    def check_obs(self, obs: Mapping) -> None:
        """Raise ``ValueError`` naming the key whose shape does not match this policy's config."""
        expected = self.cfg.obs_shapes()
        missing = [k for k in OBS_KEYS if k not in obs]
        if missing:
            raise ValueError(f"observation lacks {missing}; the policy needs {list(OBS_KEYS)}")
        for key, shape in expected.items():
            got = tuple(np.shape(obs[key]))
            if got[-len(shape):] != shape:
                raise ValueError(
                    f"observation {key!r} has shape {got} but the policy was trained on {shape} "
                    "(per sample); use a checkpoint trained for this task's observation layout"
                )

    def encode(self, obs: Mapping) -> Tensor:
        """Observation dict (numpy or tensors; unbatched or ``(B, ...)``) -> ``cond (B, C)``
        (``B = 1`` when unbatched), ``C = cfg.encoding_dim``: the global vector, then (when
        ``token_dim > 0``) the flattened object tokens and the slot mask. Treat it as opaque."""
        self.check_obs(obs)
        dev = self.device
        t = {k: _as_tensor(obs[k], dev) for k in OBS_KEYS}
        if t["objects"].dim() == 2:
            t = {k: v.unsqueeze(0) for k, v in t.items()}
        proprio = torch.cat([t[k] for k in PROPRIO_KEYS], dim=-1)
        p, xyz, rel = self.normalizer.normalize_obs(proprio, t["objects"])
        kinds = t["objects"][..., 3].round().long()
        glob, tokens, valid = self.obs_encoder(p, xyz, rel, kinds, t["object_mask"])
        if not self.cfg.token_dim:
            return glob
        return torch.cat([glob, tokens.flatten(1), valid.to(glob.dtype)], dim=-1)

    def split_cond(self, cond: Tensor) -> tuple[Tensor, Tensor | None, Tensor | None]:
        """``cond (B, C)`` -> ``(global (B, cond_dim), tokens (B, S, E) | None, valid (B, S) | None)``."""
        cfg = self.cfg
        if cond.shape[-1] != cfg.encoding_dim:
            raise ValueError(f"cond has {cond.shape[-1]} features, this policy's encode gives {cfg.encoding_dim}")
        if not cfg.token_dim:
            return cond, None, None
        G, S, E = cfg.cond_dim, cfg.max_objects, cfg.token_dim
        tokens = cond[:, G: G + S * E].reshape(cond.shape[0], S, E)
        return cond[:, :G], tokens, cond[:, G + S * E:] > 0.5

    # -- actions ------------------------------------------------------------------------------
    def normalize(self, actions: Tensor) -> Tensor:
        """Environment actions ``(B, T, D)`` -> normalized chunk ``(B, T, D)``."""
        return self.normalizer.normalize_action(actions)

    def unnormalize(self, x: Tensor) -> Tensor:
        """Normalized chunk ``(B, T, D)`` -> environment actions ``(B, T, D)``, differentiable."""
        return self.normalizer.unnormalize_action(x)

    # -- network ------------------------------------------------------------------------------
    def network_time(self, time: int | float | Tensor, batch: int) -> Tensor:
        """Denoising time as the U-Net's ``(B,)`` float input (kind-specific scaling)."""
        raise NotImplementedError

    def model_output(self, x: Tensor, time: int | float | Tensor, cond: Tensor) -> Tensor:
        """``x (B, T, D)`` at diffusion step ``k`` / flow time ``t`` (scalar or ``(B,)``),
        ``cond (1 or B, C)`` -> ε (diffusion) or velocity (flow), ``(B, T, D)``."""
        glob, tokens, valid = self.split_cond(cond)
        return self.net(x, self.network_time(time, x.shape[0]).to(x.device), glob, tokens, valid)

    def loss(self, actions_n: Tensor, cond: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Training loss (scalar) on normalized chunks ``(B, T, D)`` with ``cond (B, C)``."""
        raise NotImplementedError

    # -- sampling -----------------------------------------------------------------------------
    def sample(
        self, obs: Mapping, num_samples: int = 1, num_steps: int | None = None,
        generator: torch.Generator | None = None, noise: Tensor | None = None,
    ) -> Tensor:
        """Unsteered action chunks ``(B, T, D)`` in environment units (see ``vls.policies.sampling``)."""
        from vls.policies.sampling import sample_chunk

        return sample_chunk(self, obs, num_samples, num_steps, generator=generator, noise=noise)


POLICIES: dict[str, type[ChunkPolicy]] = {}


def register_policy(kind: str):
    """Class decorator: ``@register_policy("diffusion")`` makes ``make_policy`` build the class
    for ``PolicyConfig(kind="diffusion")``. The class gets ``kind`` set to the name."""

    def add(cls: type[ChunkPolicy]) -> type[ChunkPolicy]:
        if kind in POLICIES:
            raise ValueError(f"policy kind {kind!r} is already registered ({POLICIES[kind].__name__})")
        cls.kind = kind
        POLICIES[kind] = cls
        return cls

    return add


def policy_class(kind: str) -> type[ChunkPolicy]:
    """The class registered for ``kind``; unknown kinds raise ``ValueError`` naming the known."""
    import vls.policies.diffusion  # noqa: F401  (the built-in kinds register on import)
    import vls.policies.flow  # noqa: F401

    if kind not in POLICIES:
        raise ValueError(f"unknown policy kind {kind!r}; choose from {sorted(POLICIES)}")
    return POLICIES[kind]


def make_policy(cfg: PolicyConfig, device: str | torch.device = "cpu") -> ChunkPolicy:
    """``PolicyConfig`` -> an untrained policy of the registered ``cfg.kind`` on ``device``."""
    return policy_class(cfg.kind)(cfg).to(device)

"""Backend registry: ``@register_backend("name")`` on a ``VLMClient`` subclass, ``make_vlm(cfg)``."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from rewards.vlm.config import VLMConfig

if TYPE_CHECKING:
    from rewards.vlm.client import VLMClient

VLM_BACKENDS: dict[str, type[VLMClient]] = {}


def register_backend(name: str) -> Callable[[type[VLMClient]], type[VLMClient]]:
    def deco(cls: type[VLMClient]) -> type[VLMClient]:
        if name in VLM_BACKENDS and VLM_BACKENDS[name] is not cls:
            raise ValueError(f"VLM backend {name!r} is already registered by {VLM_BACKENDS[name].__name__}")
        VLM_BACKENDS[name] = cls
        return cls
    return deco


def make_vlm(cfg: VLMConfig | None = None, **kwargs: Any) -> VLMClient:
    """Build the backend ``cfg.backend`` names; ``kwargs`` go to its constructor (e.g. the
    replay backend's ``transcript=``)."""
    cfg = cfg or VLMConfig()
    if cfg.backend not in VLM_BACKENDS:
        raise ValueError(f"unknown VLM backend {cfg.backend!r}; choose from {sorted(VLM_BACKENDS)}")
    return VLM_BACKENDS[cfg.backend](cfg, **kwargs)

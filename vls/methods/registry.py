"""The plug-in seam: methods that sample differently, not only with another config.

A plug-in registers a method name twice over: its config transform goes into
``vls.steering.methods.METHODS`` (the one registry every command, suite and ``RunConfig``
checks), copied from the method it runs ``like`` (``base`` for a method on its own, ``vls`` for
one composed with VLS guidance), and its *sampler builder* goes into ``PLUGINS``::

    register_plugin("gpc", like="base", build=build_gpc)

``build(run_cfg, policy, device) -> sampler`` is called once per agent; the frozen extra parts
it needs (a second policy, a value function, an action head) are loaded once per process
through ``cached``. The sampler has ``steer``'s inputs and output plus the observation and the
chunk index::

    sampler(policy, cond, reward_fn, adapter, steer_cfg, *, guidance_weight, generator,
            action_reward, obs, index) -> SteeringResult

``SteeredAgent.act`` calls it in place of ``vls.steering.steer`` when ``plugin_sampler`` finds
one for the run's method (``None`` for every other method: they keep ``steer``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import torch
from torch import Tensor

from vls.steering.methods import METHODS, register_method
from vls.steering.sampler import SteeringResult

logger = logging.getLogger(__name__)


class PluginSampler(Protocol):
    def __call__(self, policy, cond: Tensor, reward_fn, adapter, cfg, *, guidance_weight: float,
                 generator: torch.Generator, action_reward, obs: dict, index: int) -> SteeringResult:
        """One chunk, as ``vls.steering.steer`` returns it."""


Build = Callable[[Any, Any, str], PluginSampler]
PLUGINS: dict[str, Build] = {}
_PARTS: dict[tuple, Any] = {}


def register_plugin(name: str, *, like: str, build: Build) -> None:
    """Register method ``name``: the config transform of method ``like`` and a sampler builder."""
    if like not in METHODS:
        raise ValueError(f"unknown method {like!r} to run {name!r} like; choose from {sorted(METHODS)}")
    if name in PLUGINS:
        raise ValueError(f"plug-in {name!r} is already registered")
    transform = METHODS[like]
    register_method(name)(lambda s, c: transform(s, c))
    PLUGINS[name] = build


def plugin_sampler(run_cfg, policy, device: str = "cpu") -> PluginSampler | None:
    """The plug-in sampler of ``run_cfg.method`` built for ``policy``, or None (use ``steer``)."""
    build = PLUGINS.get(run_cfg.method)
    return None if build is None else build(run_cfg, policy, device)


def cached(key: tuple, load: Callable[[], Any]) -> Any:
    """``load()`` once per process for ``key`` (frozen parts: loaded weights never change)."""
    if key not in _PARTS:
        _PARTS[key] = load()
    return _PARTS[key]


def checkpoint_folder(name: str, task: str) -> Path:
    """``name`` with ``{task}`` filled -> a folder (a bundled name or a path)."""
    from vls.policies.checkpoint import resolve_checkpoint

    return resolve_checkpoint(name.replace("{task}", task))


def policy_name(name: str, task: str) -> str:
    """``diffusion`` / ``flow`` -> the bundled ``<kind>_<task>``; anything else as is."""
    return f"{name}_{task}" if name in ("diffusion", "flow") else name.replace("{task}", task)


def with_chosen(res: SteeringResult, chunk: Tensor, adapter, reward_fn, action_reward=None,
                **trace: float) -> SteeringResult:
    """``res`` with its chosen particle replaced by ``chunk (T, D)`` (environment actions), its
    trajectory and rewards re-scored when ``res`` was scored, and ``trace`` values added (0-dim).

    The controller reads the chosen chunk's reward, so a plug-in that changes the executed chunk
    (an ensemble, a refinement) re-scores it here.
    """
    b = res.best_index
    particles = res.particles.clone()
    particles[b] = chunk.to(particles.dtype)
    traj, rewards, stage = res.traj, res.rewards.clone(), res.stage_rewards.clone()
    if traj is not None and adapter is not None:
        with torch.no_grad():
            new_traj = adapter(chunk[None].to(particles.dtype))
            traj = traj.clone()
            traj[b] = new_traj[0].to(traj.dtype)
            if reward_fn is not None:
                try:
                    r = float(reward_fn(new_traj)[0])
                    stage[b] = r
                    rewards[b] = r + (float(action_reward(chunk[None])[0]) if action_reward is not None else 0.0)
                except Exception as exc:  # generated code may raise anything
                    logger.warning("re-scoring the plug-in's chunk failed: %s", exc)
    tr = dict(res.trace)
    tr.update({k: torch.tensor(float(v)) for k, v in trace.items()})
    return SteeringResult(chunk=chunk.detach(), particles=particles, best_index=b, rewards=rewards,
                          stage_rewards=stage, weights=res.weights, traj=traj, trace=tr,
                          warnings=list(res.warnings))

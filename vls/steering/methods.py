"""Method names -> (SteeringConfig, ControllerConfig): the full method, ablations and baselines.

``resolve_method(name, steering_cfg, controller_cfg)`` starts from the user's resolved configs
(preset + ``--set``) and switches off what the method removes; everything else is kept, so an
ablation differs from ``vls`` in exactly one component. ``base`` and ``best-of-n`` run the
policies' plain deterministic samplers (the defaults of ``vls.policies.sampling``: DDIM η = 0,
Euler, clean estimates and output clipped to the data range, ±1 normalized), so ``base``
reproduces ``policy.sample`` exactly whatever a preset widens for steering; the steered methods
keep the config's stochastic sampler (η, flow_noise) and clips, which FK resampling and targets
outside the training region need. Plug-ins add names with
``@register_method("name")``.

| name | what changes |
|---|---|
| ``base`` | frozen policy alone with its plain sampler (DDIM η = 0 / Euler, clip ±1): B = 1, no guidance, FK, RBF or MCMC, no stage queries |
| ``vls`` | nothing: the full method |
| ``vls-no-grad`` | no gradient guidance (FK, RBF, MCMC kept) |
| ``vls-no-fk`` | no Feynman–Kac resampling |
| ``vls-no-rbf`` | no repulsion |
| ``vls-no-mcmc`` | one update per denoising step (M = 1) |
| ``vls-mcmc-all`` | M inner updates on every denoising step (``mcmc_window = [0, 1]``, the paper's schedule; the tabletop preset's default runs them on the last 20% only) |
| ``vls-guide-all`` | gradient guidance and FK on every denoising step (``guidance_window = fk_window = [0, 1]``, the paper's schedule; the tabletop preset's default guides on the last half only) |
| ``vls-mcmc-early`` | M inner updates only in the first 20% of the denoising steps (``mcmc_window = [0, 0.2]``), one elsewhere |
| ``vls-mcmc-late`` | M inner updates only in the last 20% of the denoising steps (``mcmc_window = [0.8, 1]``), one elsewhere |
| ``vls-mcmc-2`` | two inner updates on every denoising step (``mcmc_steps = 2``) |
| ``vls-mcmc-first`` | M inner updates only on the first (noisiest) denoising step (``mcmc_window = [0, 0.1]`` at 10 steps) |
| ``vls-fixed-lambda`` | λ = λ_max on every chunk (no Eq. 8) |
| ``vls-single-threshold`` | one switching threshold instead of the Schmitt trigger |
| ``vls-no-hold`` | no reward on the gripper channel: no grasp hold, no reopening for a retried grasp (``steering.grasp_hold = 0``) |
| ``best-of-n`` | B samples of the frozen policy's plain sampler (clip ±1), the best by the same reward: no guidance, FK, RBF, MCMC |
| ``itps`` | plain gradient guidance (with MCMC, ITPS's stochastic sampling) at a fixed λ, no FK, no RBF, no task-space step |
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from vls.controller import ControllerConfig
from vls.steering.config import SteeringConfig

# the plain samplers' bounds on x̂0 and on the output: the data range, on every channel
# (clip_gripper None: the gripper's follows the arm's)
PLAIN_BOUNDS = dict(clip_x0=1.0, clip_output=1.0, clip_gripper=None)

MethodFn = Callable[[SteeringConfig, ControllerConfig], tuple[SteeringConfig, ControllerConfig]]
METHODS: dict[str, MethodFn] = {}


def register_method(name: str) -> Callable[[MethodFn], MethodFn]:
    """Decorator adding ``fn(steering_cfg, controller_cfg) -> (steering_cfg, controller_cfg)``."""

    def add(fn: MethodFn) -> MethodFn:
        if name in METHODS:
            raise ValueError(f"method {name!r} is already registered")
        METHODS[name] = fn
        return fn

    return add


def resolve_method(
    name: str, steering_cfg: SteeringConfig | None = None,
    controller_cfg: ControllerConfig | None = None,
) -> tuple[SteeringConfig, ControllerConfig]:
    """Configs for method ``name`` built from the given (or default) configs."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; choose from {sorted(METHODS)}")
    s = SteeringConfig() if steering_cfg is None else steering_cfg
    c = ControllerConfig() if controller_cfg is None else controller_cfg
    return METHODS[name](s, c)


@register_method("base")
def _base(s, c):
    return (replace(s, batch_size=1, guidance=False, fk=False, rbf=False, mcmc_steps=1, eta=0.0,
                    flow_noise=0.0, **PLAIN_BOUNDS),
            replace(c, max_vlm_queries=0))


@register_method("vls")
def _vls(s, c):
    return s, c


@register_method("vls-no-grad")
def _no_grad(s, c):
    return replace(s, guidance=False), c


@register_method("vls-no-fk")
def _no_fk(s, c):
    return replace(s, fk=False), c


@register_method("vls-no-rbf")
def _no_rbf(s, c):
    return replace(s, rbf=False), c


@register_method("vls-no-mcmc")
def _no_mcmc(s, c):
    return replace(s, mcmc_steps=1, mcmc_schedule=None), c


@register_method("vls-mcmc-all")
def _mcmc_all(s, c):
    return replace(s, mcmc_window=[0.0, 1.0], mcmc_schedule=None), c


@register_method("vls-guide-all")
def _guide_all(s, c):
    return replace(s, guidance_window=[0.0, 1.0], fk_window=[0.0, 1.0]), c


@register_method("vls-mcmc-early")
def _mcmc_early(s, c):
    return replace(s, mcmc_window=[0.0, 0.2], mcmc_schedule=None), c


@register_method("vls-mcmc-late")
def _mcmc_late(s, c):
    return replace(s, mcmc_window=[0.8, 1.0], mcmc_schedule=None), c


@register_method("vls-mcmc-2")
def _mcmc_2(s, c):
    return replace(s, mcmc_steps=2, mcmc_window=[0.0, 1.0], mcmc_schedule=None), c


@register_method("vls-mcmc-first")
def _mcmc_first(s, c):
    return replace(s, mcmc_window=[0.0, 0.1], mcmc_schedule=None), c


@register_method("vls-fixed-lambda")
def _fixed_lambda(s, c):
    return s, replace(c, adaptive=False)


@register_method("vls-single-threshold")
def _single_threshold(s, c):
    return s, replace(c, switching="single")


@register_method("vls-no-hold")
def _no_hold(s, c):
    return replace(s, grasp_hold=0.0), c


@register_method("best-of-n")
def _best_of_n(s, c):
    return (replace(s, guidance=False, fk=False, rbf=False, mcmc_steps=1, select="best", eta=0.0,
                    flow_noise=0.0, **PLAIN_BOUNDS), c)


@register_method("itps")
def _itps(s, c):
    return (replace(s, guidance=True, fk=False, rbf=False, precondition="none"),
            replace(c, adaptive=False))

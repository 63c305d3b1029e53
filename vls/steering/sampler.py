"""The steering sampler: VLS Algorithm 1 around a frozen diffusion or flow-matching policy.

Time conventions are those of ``vls.policies.schedulers``: diffusion walks integer steps
``k = K..1`` to 0 (ε-prediction), flow walks ``t = 0 (noise) .. 1 (action)`` (velocity), so the
flow guidance of Eq. 3 adds ``+λ∇R`` to the velocity. All particles move together as one
``(B, T, D)`` tensor in the policy's normalized action space; randomness comes only from the
explicit ``generator`` (same generator state, config and inputs on CPU ⇒ identical result).

One chunk, top to bottom (each step is a small function in ``guidance``, ``repulsion``,
``resampling``)::

    x ~ N(0, I)                                   B proposals, (B, T, D)
    for each denoising step (k -> k_next, or t -> t_next):
        score     base ε / v at x, reward R(x) and ∇R            (guidance.score_particles)
        resample  log_w += log G (FK potential); if ESS low: copy   (resampling)
                  particles by weight, reset log_w
        for m in 1..M (MCMC inner updates):
            if m > 1: x = renoise(x_next, back to the level of x), score again
            correction = λ·(Eq. 2 / 3 of ∇R), clipped + rbf_coef·(Eq. 2 / 3 of repulsion)
                                                                  (early steps only)
            x_next = scheduler step with base_out + correction
        x = x_next
    R_final = R(x); log_w += final potential; pick best (or sample by weight)

Resampling happens at the start of a step, on the rewards already computed for the guidance of
that step, so FK costs no extra reward evaluation; the stochastic step right after it lets
copies diverge. The final clean chunk gets its potential folded into the returned weights.
Each MCMC inner update re-scores the re-noised chunk (fresh base prediction, ∇R and repulsion),
as ITPS's stochastic sampling does, rather than reusing one gradient for all M updates.

Why one file of ~410 lines: Algorithm 1 reads top to bottom in ``steer`` on purpose (the
unrolled loop); its helpers beside it are the steps it names.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import torch
from torch import Tensor
from torch.profiler import record_function

from vls.policies.base import DenoisingPolicy
from vls.steering.config import SteeringConfig
from vls.steering.guidance import (
    Scored,
    clip_clean_shift,
    clip_correction,
    guidance_correction,
    normalized_reward,
    score_particles,
)
from vls.steering.repulsion import repulsion
from vls.steering.resampling import (
    effective_sample_size,
    normalized_weights,
    resample_indices,
    should_resample,
    update_log_weights,
)
from vls.steering.task_space import TaskSpaceStep

logger = logging.getLogger(__name__)

TRACE_KEYS = (
    "time", "reward_mean", "reward_max", "ess", "lambda", "guidance_norm", "repulsion_norm",
    "resampled",
)


@dataclass
class SteeringResult:
    """What one steered chunk produced.

    chunk: ``(T, D)`` environment actions of the chosen particle (``particles[best_index]``).
    particles: ``(B, T, D)`` environment actions of all final particles.
    best_index: which particle was chosen.
    rewards: ``(B,)`` final rewards of the particles, ``action_reward`` included: what FK and
        selection use (NaN where the reward was unusable).
    stage_rewards: ``(B,)`` the same without ``action_reward``: the stage program's own reward.
    weights: ``(B,)`` final normalized FK weights (uniform without FK).
    traj: ``(B, T, 3)`` end-effector trajectories of the particles (adapter output), or None.
    trace: per-denoising-step tensors ``(n_steps,)``: ``time`` (k or t), ``reward_mean``,
        ``reward_max`` (NaN where not scored), ``ess``, ``lambda``, ``guidance_norm`` and
        ``repulsion_norm`` (mean per-particle L2 norm of the correction, model-output units,
        first inner update), ``resampled`` (bool); plus 0-dim ``guidance_disabled`` (bool) and
        ``num_resamples``.
    warnings: messages about a reward that was unusable for this chunk.
    """

    chunk: Tensor
    particles: Tensor
    best_index: int
    rewards: Tensor
    stage_rewards: Tensor
    weights: Tensor
    traj: Tensor | None
    trace: dict[str, Tensor]
    warnings: list[str] = field(default_factory=list)

    @property
    def reward(self) -> float:
        """The stage program's final reward of the chosen particle (what the controller's
        Eq. 8/9 read). A term on the actions (the grasp hold) is left out: it would hold the
        stage's progress down while it acts, and so keep itself on."""
        return float(self.stage_rewards[self.best_index])


def time_grid(policy: DenoisingPolicy, num_steps: int) -> list[tuple[int | float, int | float]]:
    """Pairs ``(time, time_next)``: diffusion ``(k, k_next)`` down to 0, flow ``(t, t_next)`` up to 1."""
    return policy.schedule.grid(num_steps)


def action_bound(arm: float | None, cfg: SteeringConfig, x: Tensor) -> Tensor | None:
    """Per-channel bound ``(D,)`` on normalized actions like ``x (..., D)``: ``arm`` on the joint
    channels (``None`` = unbounded), ``cfg.clip_gripper`` (default: ``arm``) on the last one,
    the gripper command; ``None`` when neither bounds anything."""
    gripper = arm if cfg.clip_gripper is None else cfg.clip_gripper
    if arm is None and gripper is None:
        return None
    bound = torch.full((x.shape[-1],), torch.inf if arm is None else arm, dtype=x.dtype, device=x.device)
    if gripper is not None:
        bound[-1] = gripper
    return bound


def transition(
    policy: DenoisingPolicy, x: Tensor, out: Tensor, time, time_next, cfg: SteeringConfig,
    generator: torch.Generator,
) -> Tensor:
    """One scheduler step of ``x (B, T, D)`` with the (guided) model output ``out``; the
    stochasticity and the clean-estimate bound are the config's for the policy's schedule
    (``SteeringConfig.step_noise`` / ``clips_clean_estimate``)."""
    sched = policy.schedule
    clip = action_bound(cfg.clip_x0, cfg, x) if cfg.clips_clean_estimate(sched) else None
    x_next, _ = sched.step(x, out, time, time_next, noise=cfg.step_noise(sched), clip=clip,
                           generator=generator)
    return x_next


def renoise(policy: DenoisingPolicy, x_next: Tensor, time_next, time, generator) -> Tensor:
    """Back from ``time_next`` to the noisier ``time`` (between MCMC inner updates)."""
    return policy.schedule.renoise(x_next, time_next, time, generator=generator)


@dataclass(frozen=True)
class StepPlan:
    """What one denoising step spends: gradient guidance, FK reweighting / resampling, RBF
    repulsion, and ``mcmc`` network passes (1 = no MCMC)."""

    guide: bool
    fk: bool
    repel: bool
    mcmc: int


def in_window(i: int, n: int, window) -> bool:
    """Whether step ``i`` of ``n`` (0 = the first, noisiest) lies in ``window = (start, end)``,
    fractions of the denoising run: ``round(start·n) <= i < round(end·n)``."""
    lo, hi = window
    return round(lo * n) <= i < round(hi * n)


def step_plan(cfg: SteeringConfig, schedule, n_steps: int) -> list[StepPlan]:
    """The per-step schedule of ``cfg`` over ``n_steps`` denoising steps (``SteeringConfig``:
    ``guidance_window``, ``fk_window``, ``rbf_early_fraction``, ``mcmc_window`` /
    ``mcmc_schedule``). Switches that are off globally (``guidance``, ``fk``, ``rbf``) stay off."""
    M = cfg.inner_steps(schedule)
    if cfg.mcmc_schedule is not None and len(cfg.mcmc_schedule) != n_steps:
        raise ValueError(f"steering.mcmc_schedule has {len(cfg.mcmc_schedule)} entries for "
                         f"{n_steps} denoising steps; give one count per step")
    rbf_steps = round(cfg.rbf_early_fraction * n_steps) if cfg.rbf and cfg.rbf_coef > 0 else 0
    return [StepPlan(
        guide=in_window(i, n_steps, cfg.guidance_window),
        fk=in_window(i, n_steps, cfg.fk_window),
        repel=i < rbf_steps,
        mcmc=(int(cfg.mcmc_schedule[i]) if cfg.mcmc_schedule is not None
              else M if in_window(i, n_steps, cfg.mcmc_window) else 1),
    ) for i in range(n_steps)]


def _per_particle_norm(v: Tensor) -> Tensor:
    return v.flatten(1).norm(dim=1).mean()


def steering_correction(
    policy: DenoisingPolicy, x: Tensor, s: Scored, time, lam: float, cfg: SteeringConfig, *,
    repel: bool,
) -> tuple[Tensor, Tensor | None, Tensor | None]:
    """Additive correction to the model output at ``x (B, T, D)``: clipped reward guidance
    (λ, Eq. 2 / 3; ``guidance_clip`` in model-output units, then ``guidance_x0_clip`` on the
    shift of the clean estimate) plus RBF repulsion (``rbf_coef``, same equations) when ``repel``.

    Returns ``(correction, guidance norm, repulsion norm)``; a norm is None when its term is off.
    """
    correction = torch.zeros_like(x)
    g_norm = r_norm = None
    if lam > 0 and s.grad is not None:
        with record_function("steer/guidance"):
            g = clip_correction(guidance_correction(policy, time, s.grad, lam), cfg.guidance_clip)
            g = clip_clean_shift(policy, g, time, cfg.guidance_x0_clip)
            correction, g_norm = correction + g, _per_particle_norm(g)
    if repel:
        with record_function("steer/repulsion"):
            direction = repulsion(x, kernel=cfg.rbf_kernel, eps=cfg.rbf_eps)
            rep = guidance_correction(policy, time, direction, cfg.rbf_coef)
            correction, r_norm = correction + rep, _per_particle_norm(rep)
    return correction, g_norm, r_norm


def feynman_kac_step(
    x: Tensor, s: Scored, log_w: Tensor, r_prev: Tensor, step: int, cfg: SteeringConfig,
    generator: torch.Generator,
) -> tuple[Tensor, Scored, Tensor, Tensor, float, bool]:
    """Fold this step's potential into ``log_w (B,)`` and resample when triggered.

    Returns ``(x, s, log_w, r_prev, ess, resampled)``; on a resample ``x``, ``s`` and ``r_prev``
    are gathered by ancestor and ``log_w`` is reset to zero (see ``vls.steering.resampling``).
    """
    with record_function("steer/resample"):
        log_w, r_prev = update_log_weights(log_w, s.reward, r_prev, tau=cfg.fk_tau,
                                           potential=cfg.fk_potential)
        ess = float(effective_sample_size(log_w))
        if not should_resample(step, ess, x.shape[0], trigger=cfg.resample_trigger,
                               ess_threshold=cfg.ess_threshold, interval=cfg.resample_interval):
            return x, s, log_w, r_prev, ess, False
        idx = resample_indices(normalized_weights(log_w), cfg.resample, generator)
        s = Scored(s.out[idx], s.reward[idx], None if s.grad is None else s.grad[idx])
        return x[idx], s, torch.zeros_like(log_w), r_prev[idx], ess, True


def steer(
    policy: DenoisingPolicy, cond: Tensor, reward_fn, adapter, cfg: SteeringConfig, *,
    guidance_weight: float = 1.0, generator: torch.Generator, action_reward=None,
    prefix: Tensor | None = None,
) -> SteeringResult:
    """Sample one steered action chunk from the frozen ``policy``.

    cond: ``(1, C)`` from ``policy.encode(obs)``; its device is where everything runs.
    reward_fn: ``traj (B, T, 3) -> (B,)`` (e.g. ``lambda tr: prog.reward(stage, kp, tr)``);
        may be ``None`` when nothing needs a reward (no guidance, no FK, B = 1).
    adapter: ``actions (B, T, D) -> traj (B, T, 3)`` (``vls.policies.adapters``).
    guidance_weight: the controller's unitless weight ``w ∈ [0, 1]`` for this chunk
        (``StageController.guidance_weight``: Eq. 8's sigmoid, 1 when not adaptive, 0 with
        guidance off); the chunk is guided with ``λ = w · cfg.lambda_max``.
    generator: on ``cond.device``; the only source of randomness.
    action_reward: optional ``actions (B, T, D) -> (B,)`` added to ``reward_fn``'s value wherever
        it is used (guidance, FK, selection); trusted code such as
        ``vls.steering.grasp_hold.grasp_hold_reward``. Needs a ``reward_fn``.
    prefix: optional ``(d, D)`` environment actions, ``1 <= d < T``, the chunk must begin with
        (overlapped execution: what the robot executes while this chunk is computed). The chunk
        is inpainted: after every step the first ``d`` entries of every particle are a fresh
        draw of ``q(x_time | prefix)`` (``prefix`` itself at the clean level), so the rest is
        denoised, guided and scored as the continuation of the given actions.
    """
    cfg.check_for(policy.schedule)
    w = float(guidance_weight)
    if not 0.0 <= w <= 1.0:
        raise ValueError(f"guidance_weight must be in [0, 1] (λ = w · steering.lambda_max), got {w}")
    lam = w * cfg.lambda_max
    B, dev = cfg.batch_size, cond.device
    guide = cfg.guidance and lam > 0
    use_fk = cfg.fk and B > 1
    if reward_fn is None and (guide or use_fk or (B > 1 and cfg.select == "best")):
        raise ValueError(
            "steer needs a reward_fn for guidance, FK resampling or best-of-B selection; pass one "
            "or use the 'base' method (B=1, no guidance, no FK)"
        )
    if action_reward is not None and reward_fn is None:
        raise ValueError("steer got an action_reward but no reward_fn: the action term is added "
                         "to a stage reward")
    if reward_fn is not None and adapter is None:
        raise ValueError("steer got a reward_fn but no adapter: rewards score EE trajectories "
                         "(B, T, 3); pass the policy's action-to-trajectory adapter")
    if generator.device.type != torch.device(dev).type:
        raise ValueError(f"generator is on {generator.device} but cond is on {dev}; create it "
                         f"with torch.Generator(device={str(dev)!r})")
    reward = None if reward_fn is None else normalized_reward(policy, adapter, reward_fn, action_reward)
    task_space = None
    if guide and cfg.precondition == "task_space":
        task_space = TaskSpaceStep(policy, adapter, reward_fn, action_reward,
                                   damping=cfg.precondition_damping)
    grid = time_grid(policy, cfg.num_steps)
    n_steps = len(grid)
    plan = step_plan(cfg, policy.schedule, n_steps)
    warnings: list[str] = []

    x = torch.randn((B, policy.horizon, policy.action_dim), generator=generator, device=dev,
                    dtype=cond.dtype)
    inpaint = _inpainter(policy, prefix, x, generator)
    x = inpaint(x, grid[0][0])
    log_w = torch.zeros(B, device=dev, dtype=x.dtype)
    r_prev = torch.zeros(B, device=dev, dtype=x.dtype)
    rows: dict[str, list] = {k: [] for k in TRACE_KEYS}  # floats/bools, or 0-dim tensors on dev
    zero, nan = torch.zeros((), device=dev), torch.full((), float("nan"), device=dev)

    def score(x_now: Tensor, time, *, grad: bool, fk: bool) -> Scored:
        nonlocal guide, use_fk
        s = score_particles(policy, x_now, time, cond, reward, score_on=cfg.score_on,
                            need_reward=use_fk and fk, need_grad=guide and grad,
                            task_space=task_space)
        if s.error is not None:
            msg = f"guidance and FK off for the rest of this chunk: {s.error}"
            logger.warning(msg)
            warnings.append(msg)
            guide, use_fk = False, False
        return s

    for i, (time, time_next) in enumerate(grid):
        p = plan[i]                                           # what this step spends
        s = score(x, time, grad=p.guide, fk=p.fk)             # base ε / v, R and ∇R at x_k
        ess, resampled = float(B), False
        if use_fk and p.fk and s.reward is not None:          # FK reweighting / resampling
            x, s, log_w, r_prev, ess, resampled = feynman_kac_step(
                x, s, log_w, r_prev, i, cfg, generator)
        lam_i = lam if guide and p.guide else 0.0
        rows["time"].append(float(time))
        rows["reward_mean"].append(nan if s.reward is None else s.reward.mean())
        rows["reward_max"].append(nan if s.reward is None else s.reward.max())
        rows["ess"].append(ess)
        rows["resampled"].append(resampled)
        rows["lambda"].append(lam_i)

        x_cur = x_next = x
        for m in range(p.mcmc):                               # MCMC inner updates
            if m > 0:
                with record_function("steer/mcmc_renoise"):
                    x_cur = renoise(policy, x_next, time_next, time, generator)
                s = score(x_cur, time, grad=p.guide, fk=False)  # FK reads the step's first score
                lam_i = lam if guide and p.guide else 0.0
            corr, g_norm, r_norm = steering_correction(
                policy, x_cur, s, time, lam_i, cfg, repel=p.repel)
            if m == 0:
                rows["guidance_norm"].append(zero if g_norm is None else g_norm)
                rows["repulsion_norm"].append(zero if r_norm is None else r_norm)
            with record_function("steer/step"):               # Eq. 2 / Eq. 3 inside the step
                x_next = inpaint(transition(policy, x_cur, s.out + corr, time, time_next, cfg,
                                            generator), time_next)
        x = x_next

    with record_function("steer/final"):
        bound = action_bound(cfg.clip_output, cfg, x)
        if bound is not None:
            x = inpaint(x.clamp(-bound, bound), grid[-1][1])
        with torch.no_grad():
            actions = policy.unnormalize(x)
            traj, stage_r = _final_scores(adapter, reward_fn, actions, warnings)
            final_r = stage_r
            if stage_r is not None and action_reward is not None:
                final_r = stage_r + action_reward(actions).detach().to(stage_r.dtype)
        if use_fk and final_r is not None and bool(torch.isfinite(final_r).all()):
            log_w, _ = update_log_weights(log_w, final_r, r_prev, tau=cfg.fk_tau,
                                          potential=cfg.fk_potential)
        weights = normalized_weights(log_w) if use_fk else torch.full((B,), 1.0 / B, device=dev)
        best = _select(cfg, final_r, weights, use_fk, generator)

    trace = {k: torch.stack(v).float().cpu() if isinstance(v[0], Tensor) else torch.tensor(v)
             for k, v in rows.items()}
    trace["guidance_disabled"] = torch.tensor(bool(warnings))
    trace["num_resamples"] = trace["resampled"].sum()
    unusable = torch.full((B,), float("nan"))
    return SteeringResult(
        chunk=actions[best].detach(), particles=actions.detach(), best_index=best,
        rewards=unusable if final_r is None else final_r.detach().cpu(),
        stage_rewards=unusable if stage_r is None else stage_r.detach().cpu(),
        weights=weights.detach().cpu(),
        traj=None if traj is None else traj.detach(), trace=trace, warnings=warnings,
    )


def _inpainter(policy: DenoisingPolicy, prefix: Tensor | None, x: Tensor, generator):
    """``(x, time) -> x`` with its first ``d`` steps replaced by a draw of ``q(x_time | prefix)``
    (see ``steer``'s ``prefix``); the identity without a prefix."""
    if prefix is None:
        return lambda x_now, time: x_now
    B, T, D = x.shape
    if prefix.dim() != 2 or prefix.shape[1] != D or not 1 <= prefix.shape[0] < T:
        raise ValueError(f"prefix must be (d, {D}) with 1 <= d < {T}, got {tuple(prefix.shape)}")
    given = policy.normalize(prefix.to(x.device, x.dtype))[None].expand(B, -1, -1)
    d = given.shape[1]

    def inpaint(x_now: Tensor, time) -> Tensor:
        return torch.cat([policy.schedule.noised(given, time, generator), x_now[:, d:]], dim=1)

    return inpaint


def _final_scores(adapter, reward_fn, actions: Tensor, warnings: list[str]):
    """Adapter trajectory and the stage rewards of the clean chunks; rewards None when unusable."""
    if adapter is None:
        return None, None
    try:
        traj = adapter(actions)
    except Exception as exc:
        msg = f"adapter raised {type(exc).__name__}: {exc}"
        logger.warning(msg)
        warnings.append(msg)
        return None, None
    if reward_fn is None:
        return traj, None
    try:
        r = reward_fn(traj)
    except Exception as exc:  # generated code may raise anything
        msg = f"final reward raised {type(exc).__name__}: {exc}; choosing particle by weight"
        logger.warning(msg)
        warnings.append(msg)
        return traj, None
    if not isinstance(r, Tensor) or tuple(r.shape) != (actions.shape[0],):
        msg = f"final reward has shape {getattr(r, 'shape', type(r))}, expected ({actions.shape[0]},)"
        logger.warning(msg)
        warnings.append(msg)
        return traj, None
    r = r.detach().to(actions.dtype)
    if not torch.isfinite(r).all():
        msg = "final reward is NaN/inf for some particles; they rank last"
        logger.warning(msg)
        warnings.append(msg)
        r = torch.where(torch.isfinite(r), r, torch.full_like(r, float("nan")))
    return traj, r


def _select(cfg: SteeringConfig, final_r: Tensor | None, weights: Tensor, use_fk: bool,
            generator: torch.Generator) -> int:
    B = weights.shape[0]
    if B == 1:
        return 0
    if cfg.select == "best":
        if final_r is None or not torch.isfinite(final_r).any():
            return int(torch.argmax(weights))
        return int(torch.argmax(torch.nan_to_num(final_r, nan=float("-inf"))))
    if use_fk and torch.isfinite(weights).all():
        p = weights
    elif final_r is not None and torch.isfinite(final_r).any():
        p = torch.softmax(torch.nan_to_num(final_r, nan=float("-inf")) / cfg.fk_tau, dim=0)
    else:
        p = torch.full_like(weights, 1.0 / B)
    return int(torch.multinomial(p, 1, generator=generator))

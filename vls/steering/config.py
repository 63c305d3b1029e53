"""``SteeringConfig``: every switch of the steering sampler (VLS paper, Sec. 4.2 and Table 2).

The dataclass defaults are generic (the paper's scales, for rewards of order 1); for the
project's own task world use the ``tabletop`` preset (``configs/steering/tabletop.yaml``,
``load_preset("tabletop")``), which is the default of ``vls run`` / ``vls eval`` and is tuned
for rewards in m² over normalized joint targets. ``configs/steering/{calvin,libero_pro,
real_world}.yaml`` hold the paper's Table 2 rows; ``vls.steering.methods`` turns the ablations
and baselines into configs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:  # configs load without torch
    from vls.policies.schedulers import Schedule

ScoreOn = Literal["noisy", "x0", "x0_direct"]
Kernel = Literal["paper", "median"]
Resampler = Literal["multinomial", "systematic"]
Trigger = Literal["ess", "interval"]
Potential = Literal["difference", "immediate"]
Select = Literal["best", "sample"]
Precondition = Literal["none", "task_space"]


@dataclass
class SteeringConfig:
    """Options of ``vls.steering.steer``. The defaults are generic; the project's world runs the
    ``tabletop`` preset (``configs/steering/tabletop.yaml``: λ_max 1e4 with guidance_clip 1,
    score_on x0_direct, fk_tau 0.003, clip_x0 / clip_output 2.0 with clip_gripper 1.0, Schmitt
    0.95 / 0.85, mcmc_window [0.8, 1]: MCMC on the last 20% of the steps, experiments/030-latency).

    batch_size: B particles denoised together (Table 2: 20, real world 10).
    num_steps: denoising steps per chunk (DDIM steps for diffusion, Euler steps for flow).
    guidance: inject the reward gradient (Eq. 2 / Eq. 3); off for ``vls-no-grad`` / best-of-n.
    lambda_max: the guidance scale λ_max; a chunk is guided with ``λ = w · λ_max`` where ``w ∈ [0, 1]``
        is the controller's unitless guidance weight (Eq. 8; ``steer(guidance_weight=w)``).
    score_on: where the reward is scored for its gradient and for the FK potentials:
        "noisy" = on the current noisy chunk (the paper), "x0" = on the clean-action estimate
        x̂0 / x̂1 of that step (LangSteer, FK steering), with the gradient taken through the
        network (one backward pass through the policy per step); "x0_direct" = scored on x̂0 as
        well, with the network output held constant in the gradient (x̂0's formula alone maps it
        back to the noisy chunk: no backward pass through the policy, the cost of "noisy").
    precondition: "none" = guide with the plain gradient ∇_x R over the normalized actions;
        "task_space" = with the damped least-squares step ``(JᵀJ + μI)⁻¹ ∇_x R`` through the
        adapter's Jacobian J, which moves the end effector along the reward's gradient in space
        instead of along the arm's stiffest joints (``vls.steering.task_space``). Guidance only:
        FK potentials and selection score the reward itself.
    precondition_damping: μ relative to the mean nonzero eigenvalue of JᵀJ.
    guidance_clip: bound on the guidance correction, as its root-mean-square per action element
        in model-output units (ε or v); ``None`` = unbounded. The correction keeps its direction.
    guidance_x0_clip: bound on how far one guided update moves the clean-action estimate, as the
        RMS per element of that shift in normalized action units (diffusion: ``Δx̂0 = λ (1 - ᾱ_k)
        / sqrt(ᾱ_k) · ∇R``, flow: ``Δx̂1 = (1 - t) λ ∇R``); ``None`` = unbounded. A trust region:
        with rewards whose gradient stays large near the optimum (squared distances), a strong
        λ would otherwise overshoot on the last, low-noise steps. Applied after ``guidance_clip``.
    rbf: repulsion between particles (Eq. 6) during the first ``rbf_early_fraction`` of steps.
    rbf_coef: its scale, used in place of λ in Eq. 2 / Eq. 3 (Table 2: 20).
    rbf_kernel: "paper" = inverse distance 1 / (‖a_i - a_j‖ + ε) (Eq. 6); "median" = Gaussian RBF
        exp(-‖a_i - a_j‖² / h) with the median heuristic h = med² / log(B + 1) (Particle Guidance).
    rbf_eps: ε of Eq. 6.
    mcmc_steps: M inner updates per denoising step, re-noising to the same level between them;
        ``None`` = the paper's choice for the policy's schedule (``default_mcmc_steps``: 4
        diffusion, 1 flow). 1 = no MCMC.
    fk: Feynman–Kac resampling of the particles with potentials exp(R / fk_tau).
    fk_tau: temperature τ of the potentials (the paper: 1).
    fk_potential: "difference" = incremental potentials exp((R_k - R_prev) / τ), whose product
        over a particle's history telescopes to exp(R(final) / τ), so the weighted particles
        target p(a) exp(R(a) / τ); "immediate" = exp(R_k / τ) at every step (the paper's Eq. 7
        read literally; over-tilts when accumulated). Either way log-weights accumulate over
        steps that do not resample and reset to zero after a resample.
    resample: "multinomial" (the paper) or "systematic" (lower variance).
    resample_trigger: "ess" = when ESS < ess_threshold · B; "interval" = every
        ``resample_interval`` steps.
    flow_noise: share of re-drawn noise per flow step (``FlowSchedule.step(noise=...)``); FK
        needs it > 0 for flow policies unless mcmc_steps > 1, or resampled copies stay identical.
    eta: DDIM stochasticity for diffusion (0 deterministic, 1 DDPM-like); the same rule applies.
    clip_x0: bound on the diffusion clean-action estimate at every step (normalized units).
    clip_output: clamp of the final normalized chunk before ``unnormalize`` (as the plain sampler).
    clip_gripper: the bound of both clips on the last action channel, the gripper command (by the
        convention of ``vls.steering.grasp_hold``); ``None`` = the same as the arm's. Arm joint
        targets may need to leave the demonstrations' range to reach a moved object; a gripper
        command beyond its own range [0, 1] (1.0 normalized) does nothing in the arm but move
        the reward and the grasp hold.
    select: "best" = the particle with the highest final reward; "sample" = one drawn by the final
        FK weights (or by exp(R / fk_tau) when FK is off).
    guidance_window, mcmc_window, fk_window: where in the denoising run the gradient guidance,
        the MCMC inner updates and the FK reweighting / resampling act, as ``[start, end]``
        fractions of the steps (0 = the first, noisiest step; step i of n is inside when
        ``round(start·n) <= i < round(end·n)``); ``[0, 1]`` = every step. Outside the guidance
        window a step takes no gradient; outside the MCMC window it makes one update; outside
        the FK window it folds no potential (the final chunk's always is). Repulsion keeps its
        own ``rbf_early_fraction`` (the window ``[0, rbf_early_fraction]``).
    mcmc_schedule: one MCMC count per denoising step (overrides ``mcmc_steps`` and
        ``mcmc_window``); ``None`` = the window rule.
    grasp_hold: weight of the grasp-hold reward on the gripper channel, in the reward program's
        units, added while the fingers hold an object and the stage's goal is not reached, and
        (mirrored) to reopen them when a missed grasp is retried (``vls.steering.grasp_hold``);
        0 = off (the paper leaves the gripper to the policy).
    """

    batch_size: int = 20
    num_steps: int = 10
    guidance: bool = True
    lambda_max: float = 100.0
    score_on: ScoreOn = "noisy"
    precondition: Precondition = "none"
    precondition_damping: float = 0.01
    guidance_clip: float | None = None
    guidance_x0_clip: float | None = None
    rbf: bool = True
    rbf_coef: float = 20.0
    rbf_early_fraction: float = 0.3
    rbf_kernel: Kernel = "paper"
    rbf_eps: float = 1e-3
    mcmc_steps: int | None = None
    fk: bool = True
    fk_tau: float = 1.0
    fk_potential: Potential = "difference"
    resample: Resampler = "multinomial"
    resample_trigger: Trigger = "ess"
    ess_threshold: float = 0.5
    resample_interval: int = 1
    flow_noise: float = 0.5
    eta: float = 1.0
    clip_x0: float | None = 1.0
    clip_output: float | None = 1.0
    clip_gripper: float | None = None
    select: Select = "best"
    grasp_hold: float = 0.0
    guidance_window: list[float] = field(default_factory=lambda: [0.0, 1.0])
    mcmc_window: list[float] = field(default_factory=lambda: [0.0, 1.0])
    mcmc_schedule: list[int] | None = None
    fk_window: list[float] = field(default_factory=lambda: [0.0, 1.0])

    def __post_init__(self) -> None:
        for name in ("guidance_window", "mcmc_window", "fk_window"):
            window = [float(v) for v in getattr(self, name)]
            if len(window) != 2 or not 0.0 <= window[0] <= window[1] <= 1.0:
                raise ValueError(f"steering.{name} must be [start, end] with 0 <= start <= end "
                                 f"<= 1 (fractions of the denoising steps), got {window}")
            setattr(self, name, window)
        if self.mcmc_schedule is not None:
            counts = [int(m) for m in self.mcmc_schedule]
            if not counts or min(counts) < 1:
                raise ValueError(f"steering.mcmc_schedule must list one count >= 1 per denoising "
                                 f"step (1 = no MCMC), or be null, got {self.mcmc_schedule}")
            self.mcmc_schedule = counts
        if self.batch_size < 1:
            raise ValueError(f"steering.batch_size must be >= 1, got {self.batch_size}")
        if self.num_steps < 1:
            raise ValueError(f"steering.num_steps must be >= 1, got {self.num_steps}")
        if self.lambda_max < 0:
            raise ValueError(f"steering.lambda_max must be >= 0, got {self.lambda_max}")
        _choice("score_on", self.score_on, ScoreOn)
        _choice("rbf_kernel", self.rbf_kernel, Kernel)
        _choice("fk_potential", self.fk_potential, Potential)
        _choice("resample", self.resample, Resampler)
        _choice("resample_trigger", self.resample_trigger, Trigger)
        _choice("select", self.select, Select)
        _choice("precondition", self.precondition, Precondition)
        if self.precondition_damping <= 0:
            raise ValueError(
                f"steering.precondition_damping must be > 0, got {self.precondition_damping}"
            )
        for name in ("guidance_clip", "guidance_x0_clip", "clip_x0", "clip_output", "clip_gripper"):
            value = getattr(self, name)
            if value is not None and value <= 0:
                raise ValueError(f"steering.{name} must be > 0 or null, got {value}")
        if self.grasp_hold < 0:
            raise ValueError(f"steering.grasp_hold must be >= 0, got {self.grasp_hold}")
        if self.rbf_coef < 0:
            raise ValueError(f"steering.rbf_coef must be >= 0, got {self.rbf_coef}")
        if not 0.0 <= self.rbf_early_fraction <= 1.0:
            raise ValueError(
                f"steering.rbf_early_fraction must be in [0, 1], got {self.rbf_early_fraction}"
            )
        if self.rbf_eps <= 0:
            raise ValueError(f"steering.rbf_eps must be > 0, got {self.rbf_eps}")
        if self.mcmc_steps is not None and self.mcmc_steps < 1:
            raise ValueError(
                f"steering.mcmc_steps must be >= 1 (1 = no MCMC) or null (paper default by "
                f"policy kind), got {self.mcmc_steps}"
            )
        if self.fk_tau <= 0:
            raise ValueError(f"steering.fk_tau must be > 0, got {self.fk_tau}")
        if not 0.0 <= self.ess_threshold <= 1.0:
            raise ValueError(f"steering.ess_threshold must be in [0, 1], got {self.ess_threshold}")
        if self.resample_interval < 1:
            raise ValueError(
                f"steering.resample_interval must be >= 1, got {self.resample_interval}"
            )
        if not 0.0 <= self.flow_noise <= 1.0:
            raise ValueError(f"steering.flow_noise must be in [0, 1], got {self.flow_noise}")
        if not 0.0 <= self.eta <= 1.0:
            raise ValueError(f"steering.eta must be in [0, 1], got {self.eta}")

    def inner_steps(self, schedule: Schedule) -> int:
        """M for a policy on ``schedule``: ``mcmc_steps``, or the paper's choice for its family
        (``schedule.default_mcmc_steps``: 4 diffusion, 1 flow)."""
        if self.mcmc_steps is not None:
            return self.mcmc_steps
        return schedule.default_mcmc_steps

    def step_noise(self, schedule: Schedule) -> float:
        """The stochasticity of ``schedule``'s sampler step: ``eta`` (ε-prediction, DDIM's η) or
        ``flow_noise`` (velocity), as ``STEP_NOISE_OPTION`` maps them."""
        return getattr(self, STEP_NOISE_OPTION[schedule.prediction_type])

    @staticmethod
    def clips_clean_estimate(schedule: Schedule) -> bool:
        """Whether ``clip_x0`` / ``clip_gripper`` bound the clean estimate inside ``schedule``'s
        step (``CLIPS_CLEAN``): yes for ε-prediction, no for velocity (the flow samplers never
        clip x̂1)."""
        return CLIPS_CLEAN[schedule.prediction_type]

    def check_for(self, schedule: Schedule) -> None:
        """Raise ``ValueError`` when this config cannot drive a policy on ``schedule``.

        FK resampling duplicates particles; a deterministic sampler would then move the copies
        identically forever, so some noise must enter after a resample.
        """
        kind = getattr(schedule, "prediction_type", None)
        if kind not in STEP_NOISE_OPTION:
            raise ValueError(f"unknown prediction type {kind!r} of {type(schedule).__name__}; "
                             f"choose from {sorted(STEP_NOISE_OPTION)}")
        if not self.fk or self.batch_size == 1 or self.inner_steps(schedule) > 1:
            return
        if self.step_noise(schedule) == 0:
            name = STEP_NOISE_OPTION[kind]
            raise ValueError(
                f"FK resampling with a deterministic sampler ({name}=0, mcmc_steps=1) would "
                f"collapse resampled copies into one: set steering.{name}>0 (e.g. "
                f"{_NOISE_EXAMPLE[name]}), steering.mcmc_steps>1, or steering.fk=false"
            )


# which option sets each prediction type's sampler stochasticity / clean-estimate bound
STEP_NOISE_OPTION = {"epsilon": "eta", "velocity": "flow_noise"}
CLIPS_CLEAN = {"epsilon": True, "velocity": False}
_NOISE_EXAMPLE = {"eta": "1.0", "flow_noise": "0.5"}


def _choice(name: str, value: str, literal) -> None:
    options = literal.__args__
    if value not in options:
        raise ValueError(f"steering.{name} must be one of {list(options)}, got {value!r}")

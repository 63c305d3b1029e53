"""Closed-loop execution control (VLS paper, Sec. 4.3): adaptive λ and stage switching.

After every executed chunk the runner reports the chunk's reward under the current stage's
program (the final-denoising-step reward of the chosen particle, ``SteeringResult.reward``) and
the gripper state; the controller returns the guidance weight and the stage for the next chunk.
The weight is unitless, ``w ∈ [0, 1]``; the sampler owns the scale and guides with
``λ = w · λ_max`` (``steer(guidance_weight=w)``, ``SteeringConfig.lambda_max``).

Normalized stage reward (progress). Reward programs return values ``≤ 0`` that approach 0 as
the stage succeeds. With ``R_base`` the reward of the first chunk of the stage (Eq. 8's
``R_s^base``) and ``R_t`` the current one::

    ρ_t = clip(1 - R_t / R_base, 0, 1)          (R_base < 0)

so ``ρ = 0`` at the start of a stage (or when it got worse) and ``ρ → 1`` as ``R_t → 0``. When
``R_base ≥ -1e-9`` the stage started already satisfied and ``ρ = 1``.

ρ is relative, and it scores the chunk the arm *plans*. With ``R ~ -d²`` "80% done" leaves
``√0.2 ≈ 45%`` of the distance (11 cm of a 25 cm carry); a chunk that plans to end at the goal
scores near 0 while the arm is still carrying fast (traced on LIBERO: a release 8 cm from the
plate); and a stage whose first chunk already planned to reach its goal never gets far from
ρ = 0 (traced: a drawer pulled fully open, ρ ≈ 0.3). ``done_within_m`` (not in the paper; off
by default) decides completion by where the arm *is* instead: ``R_here``, the stage's reward of
staying put (the agent scores a chunk of copies of the hand's position, ``reward_here``;
without it the chunk's own reward). The programs return minus a weighted mean of squared
distances in m², so ``√(-R_here)`` is a distance in m. Within ``done_within_m`` the stage is
done, ``ρ = 1``; outside it ρ is held at most at the upper threshold: no ``reward_high``, λ no
weaker than there, and the held object is neither let go by its progress (``keep_closed``) nor
made to let go (``release``). Relative progress then only shapes λ on the way. The same
``R_here`` keeps an empty gripper open on the way to a grasp (``open_until_m``, ``hold_open``).

Adaptive guidance (Eq. 8 with Table 2's slope and offset)::

    w_t = sigmoid(slope · (offset - ρ_t)),        λ_t = w_t · λ_max (in the sampler)

Eq. 8 as printed, ``λ_max · sigmoid(1 - R_t / R_base) = λ_max · sigmoid(ρ_t)``, would *grow*
towards completion and only span ``[0.5, 0.73] · λ_max``, contradicting the text ("strong
steering when coarse correction is needed, progressively yields to π* near stage completion").
Table 2's slope 25 and offset 0.8 fix both: at ``ρ = 0`` λ is ``0.999999998 · λ_max``; it halves
at ``ρ = offset = 0.8`` -- exactly the upper switching threshold, where the VLM is asked whether
the stage is done -- and falls to ``0.0067 · λ_max`` at ``ρ = 1``. It is monotone decreasing in
progress. The first chunk of a stage uses ``w = sigmoid(slope · offset)``, i.e. full strength.

Stage switching (Eq. 9 as a Schmitt trigger on ``ρ``, Appendix B.3): a latch that goes *high*
when ``ρ > r_high`` and back *low* only when ``ρ < r_low``; each flip is a trigger
(``"reward_high"``, ``"reward_low"``), and so is every change of the gripper between open and
closed (``"gripper"``), and so is a closed gripper whose fingers, apart around an object
(opening ``≥ held_opening``), come together, or whose object the cameras saw left behind
(``observe(missed=True)``): the object slipped out or was never held (``"object_lost"``). On a
trigger the ``stage_query`` callback (the VLM's stage-switch prompt)
answers advance / maintain / reinforce and whether guidance stays on; at most
``max_vlm_queries`` are asked per episode. Without a callback, after the budget is spent, or
when the callback raises, Eq. 9 decides by itself: ``reward_high`` and "gripper closed" advance,
``reward_low`` reinforces, ``object_lost`` reinforces the stage before (the one that picked the
object up), "gripper opened" maintains. ``switching="single"`` (the ablation) uses
one threshold: every crossing of ``single_threshold`` in either direction is a trigger.

Decisions: *advance* moves to the next stage (past the last one the episode's stages are done:
``stage = 0``, guidance off), re-baselines ``R_base`` on the next chunk and resets the latch;
*reinforce* stays (or returns to the stage the decision names). On a reward drop within the
same stage it keeps the stage's ``R_base``: ρ is already low, so λ is strong again, and
progress still counts from the stage's start (re-baselined on a chunk already near the goal,
ρ would be noise and hold a carried object's release back). Anywhere else (a grasp retried
after a gripper event, a return to another stage) it re-baselines on the next chunk and
resets the latch: the new attempt counts from where the arm is now. *maintain* keeps
everything. ``guidance_on = False`` makes the weight 0.
A *reinforce* on a gripper trigger (a grasp that closed on nothing, an object lost) also asks
the next chunks to open the gripper (``reopen``) until it is seen open, so the grasp is retried
(the runner commands the gripper open for those chunks, ``RunConfig.open_on_retry``).

Why one file of ~490 lines: this docstring is the specification of Eq. 8 / Eq. 9 as built (65
lines), and the controller is one state machine whose parts only make sense together.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, Literal

from rewards.vlm.schema import ACTIONS, TRIGGERS, StageDecision

logger = logging.getLogger(__name__)

Switching = Literal["schmitt", "single"]
__all__ = ["ACTIONS", "TRIGGERS", "ControllerConfig", "StageController", "StageDecision",
           "StageQuery", "adaptive_weight", "as_decision", "normalized_progress", "within"]


@dataclass
class ControllerConfig:
    """Options of ``StageController`` (Table 2 rows in ``configs/steering/*.yaml``).

    adaptive: Eq. 8 on; off = weight 1 (λ_max) on every chunk (the ``vls-fixed-lambda`` ablation).
    slope, offset: of Eq. 8 as written in the module docstring (Table 2: 25, 0.8).
    switching: "schmitt" (Eq. 9 with hysteresis) or "single" (``vls-single-threshold``).
    r_high, r_low: Schmitt thresholds on the normalized reward (Table 2: 0.8 / 0.6).
    single_threshold: the one threshold of "single" mode; ``None`` = ``r_high``.
    gripper_trigger: treat gripper open/close changes as triggers.
    gripper_threshold: gripper value at or above which it counts as open (observation opening
        0 closed .. 1 open, or the commanded 1 open / 0 closed).
    held_opening: observed opening at or above which a closed gripper holds an object (fingers
        closed on nothing read ~0, around a 4 cm cube ~0.48); see ``keep_closed``.
    release_progress: normalized stage reward at or above which a held object may be let go
        (``keep_closed`` turns off).
    release_open: on the last stage, while a held object's stage progress is at or above this
        normalized reward, the grasp-hold reward turns to opening the gripper (``release``):
        a frozen policy trained to let go where its demonstrations did may carry the object over
        a moved goal and hover there. None (default) = the policy releases when it will.
    track_held: while the gripper holds an object, stages score the held object's path instead
        of the hand's: on the grasp, the agent looks again, takes the object whose centre is
        nearest the hand and shifts every scored trajectory by (that centre - the hand) until
        the gripper opens (``vls.agent``). For grasps away from an object's centre (a bowl's
        rim) that place it by its centre. Off = the hand's path, as the paper.
    done_within_m: completion by distance, as in the module docstring [m]: within this of the
        stage's goal (``√(-R_here) ≤``) ρ is 1, farther it is at most the upper threshold.
        None (default) = ρ as the paper, relative only. On libero_spatial 4 cm lost 8 of 40
        paired tuning episodes (experiments/028-libero, session 4): the held bowl's estimate
        is off by 2-3 cm there.
    open_until_m: while the gripper holds nothing, keep it open (``hold_open``: the grasp-hold
        reward's goal turns to "open") until the arm is within this of the stage's goal
        (``√(-R_here) ≤``, as ``done_within_m``) [m]: a frozen policy that closes where its
        demonstrations' object stood grasps air over a moved one. None (default) = the policy
        closes when it will.
    lift_check_m: with ``track_held``, once the hand has risen this far (m) above where the
        grasp closed, the agent looks once more: a held object rose with it; one whose centre
        rose less than half as much was left behind, and the controller hears ``missed`` (an
        ``object_lost`` trigger). For grasps the fingers cannot tell from nothing (a bowl's rim,
        ``held_opening`` 0). None (default) = no such look.
    max_vlm_queries: stage queries per episode (the paper: 10).
    fallback: what decides a trigger when the VLM cannot be asked: "eq9" (see module docstring)
        or "maintain" (nothing changes).
    """

    adaptive: bool = True
    slope: float = 25.0
    offset: float = 0.8
    switching: Switching = "schmitt"
    r_high: float = 0.8
    r_low: float = 0.6
    single_threshold: float | None = None
    gripper_trigger: bool = True
    gripper_threshold: float = 0.5
    held_opening: float = 0.25
    release_progress: float = 0.8
    release_open: float | None = None
    track_held: bool = False
    done_within_m: float | None = None
    open_until_m: float | None = None
    lift_check_m: float | None = None
    max_vlm_queries: int = 10
    fallback: Literal["eq9", "maintain"] = "eq9"

    def __post_init__(self) -> None:
        if self.slope <= 0:
            raise ValueError(f"controller.slope must be > 0, got {self.slope}")
        if self.switching not in ("schmitt", "single"):
            raise ValueError(
                f"controller.switching must be 'schmitt' or 'single', got {self.switching!r}")
        if not 0.0 <= self.r_low <= self.r_high <= 1.0:
            raise ValueError(f"controller thresholds need 0 <= r_low <= r_high <= 1, got "
                             f"r_low={self.r_low}, r_high={self.r_high}")
        if self.single_threshold is not None and not 0.0 <= self.single_threshold <= 1.0:
            raise ValueError(
                f"controller.single_threshold must be in [0, 1], got {self.single_threshold}")
        if not 0.0 <= self.held_opening <= self.gripper_threshold:
            raise ValueError(f"controller.held_opening must be in [0, gripper_threshold="
                             f"{self.gripper_threshold}], got {self.held_opening}")
        if self.release_open is not None and not 0.0 <= self.release_open <= 1.0:
            raise ValueError(f"controller.release_open must be in [0, 1] or null, got {self.release_open}")
        if self.done_within_m is not None and self.done_within_m <= 0:
            raise ValueError(f"controller.done_within_m must be > 0 m or null, got {self.done_within_m}")
        if self.open_until_m is not None and self.open_until_m <= 0:
            raise ValueError(f"controller.open_until_m must be > 0 m or null, got {self.open_until_m}")
        if self.lift_check_m is not None and self.lift_check_m <= 0:
            raise ValueError(f"controller.lift_check_m must be > 0 m or null, got {self.lift_check_m}")
        if self.lift_check_m is not None and not self.track_held:
            raise ValueError("controller.lift_check_m needs controller.track_held: the check follows "
                             "the object taken at the grasp")
        if not 0.0 <= self.release_progress <= 1.0:
            raise ValueError(
                f"controller.release_progress must be in [0, 1], got {self.release_progress}")
        if self.max_vlm_queries < 0:
            raise ValueError(
                f"controller.max_vlm_queries must be >= 0, got {self.max_vlm_queries}")
        if self.fallback not in ("eq9", "maintain"):
            raise ValueError(
                f"controller.fallback must be 'eq9' or 'maintain', got {self.fallback!r}")


def normalized_progress(reward: float, base: float) -> float:
    """``ρ = clip(1 - reward / base, 0, 1)`` for ``base < 0``; 1 when ``base ≥ -1e-9``."""
    if base >= -1e-9:
        return 1.0
    return min(max(1.0 - reward / base, 0.0), 1.0)


def within(reward: float, distance: float | None) -> bool:
    """Whether a stage reward (minus a weighted mean of squared distances, m²) puts the chunk
    within ``distance`` m of its goal: ``√(-reward) ≤ distance``; always True for None."""
    return distance is None or reward >= -distance * distance


def adaptive_weight(progress: float, slope: float, offset: float) -> float:
    """Eq. 8 as used here, unitless: ``sigmoid(slope · (offset - ρ))`` in (0, 1), decreasing in
    ``ρ``; the sampler multiplies it by λ_max."""
    z = slope * (offset - progress)
    return 1.0 / (1.0 + math.exp(-z)) if z >= 0 else math.exp(z) / (1.0 + math.exp(z))


@dataclass
class StageQuery:
    """What the controller hands the ``stage_query`` callback on a trigger.

    trigger: "reward_high", "reward_low" or "gripper" (as ``rewards.vlm.StageRequest.trigger``).
    reason: the trigger in words, as the paper's prompt phrases it ("gripper closed", "reward
        rose above 80%", ...).
    current_stage: 1..S; num_stages: S; chunk_index: chunks observed so far (0-based).
    reward, normalized_reward: the chunk's stage reward and ρ (None when unavailable).
    gripper_closed: gripper state after the trigger, None if unknown.
    gripper_opening: the gripper value after the trigger as observed (0 closed .. 1 open), None
        if unknown; a gripper closed on nothing reads near 0, one holding a cube stays ajar.
    queries_used: stage queries asked before this one.
    """

    trigger: str
    reason: str
    current_stage: int
    num_stages: int
    chunk_index: int
    reward: float | None
    normalized_reward: float | None
    gripper_closed: bool | None
    gripper_opening: float | None
    queries_used: int


def as_decision(answer: Any, current_stage: int = 1) -> StageDecision:
    """Accept a ``rewards.vlm.StageDecision``, or a dict / object with the same keys (``action``,
    ``guidance_on``, optional ``stage``, ``done``, ``evidence``). A missing ``stage`` is the one
    the action implies from ``current_stage``: the next one for *advance*, the same otherwise."""
    if isinstance(answer, StageDecision):
        return answer
    get = answer.get if isinstance(answer, dict) else (lambda k, d=None: getattr(answer, k, d))
    action = get("action")
    if action is None:
        raise ValueError(f"stage decision {answer!r} has no 'action'")
    stage = get("stage")
    if stage is None:
        stage = current_stage + 1 if action == "advance" else current_stage
    return StageDecision(
        action=str(action), stage=int(stage), guidance_on=bool(get("guidance_on", True)),
        raw=str(get("raw", "") or ""), done=bool(get("done", False)),
        evidence=str(get("evidence", "") or ""),
    )


StageQueryFn = Callable[[StageQuery], Any]


class StageController:
    """Per-episode state of Eq. 8 / Eq. 9. Use::

        ctrl = StageController(cfg, num_stages=prog.num_stages,
                               stage_query=ask_vlm)        # ask_vlm(StageQuery) -> decision
        while running:
            res = steer(..., guidance_weight=ctrl.guidance_weight, ...)  # stage ctrl.stage
            execute(res.chunk)
            ctrl.observe(res.reward, gripper=obs["gripper"][0])

    ``stage`` is 1..S while working and 0 once every stage is done; ``guidance_weight`` is in
    [0, 1], 0 when guidance is off. ``trace`` holds one JSON-ready dict per observed chunk.
    """

    def __init__(
        self, cfg: ControllerConfig, num_stages: int, *, stage_query: StageQueryFn | None = None,
    ) -> None:
        if num_stages < 1:
            raise ValueError(f"num_stages must be >= 1, got {num_stages}")
        self.cfg, self.num_stages = cfg, num_stages
        self.stage_query = stage_query
        self.stage = 1
        self.guidance_on = True
        self.queries_used = 0
        self.trace: list[dict] = []
        self._base: float | None = None
        self._latch = False  # Schmitt output (high) / single-threshold side (above)
        self._gripper_opening: float | None = None  # last observed gripper value
        self._reopen = False  # a missed grasp or lost object is being retried; see ``reopen``
        self._empty = False  # the cameras saw the closed gripper hold nothing; see ``holding``
        self._progress: float | None = None
        self._here: float | None = None  # the stage's reward of the arm staying put, last chunk
        self._chunks = 0

    # -- what the next chunk uses ---------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.stage == 0

    @property
    def progress(self) -> float | None:
        """ρ of the last observed chunk in this stage (None right after a switch)."""
        return self._progress

    @property
    def guidance_weight(self) -> float:
        """Unitless guidance weight ``w ∈ [0, 1]`` for the next chunk (the sampler guides with
        ``w · λ_max``): 0 when guidance is off or all stages are done; 1 when not adaptive;
        Eq. 8 of the last progress otherwise (full strength at a stage's start)."""
        if not self.guidance_on or self.done:
            return 0.0
        if not self.cfg.adaptive:
            return 1.0
        rho = 0.0 if self._progress is None else self._progress
        return adaptive_weight(rho, self.cfg.slope, self.cfg.offset)

    @property
    def keep_closed(self) -> bool:
        """Whether the next chunk should keep the gripper closed (``vls.steering.grasp_hold``):
        a stage is active, the last observed gripper is closed around an object (opening in
        ``[held_opening, gripper_threshold)``) and the stage's progress is below
        ``release_progress`` (or unknown, right after a switch) or the arm is not yet within
        ``done_within_m`` of the stage's goal."""
        rho = self._progress
        return not self.done and self.holding and (rho is None or rho < self.cfg.release_progress
                                                   or not self._near)

    @property
    def holding(self) -> bool:
        """The last observed gripper is closed around an object (opening in ``[held_opening,
        gripper_threshold)``) and the cameras have not seen it hold nothing since it closed."""
        return (bool(self._gripper_closed) and self._gripper_opening >= self.cfg.held_opening
                and not self._empty)

    @property
    def release(self) -> bool:
        """Whether the next chunk should open the gripper to let the held object go: the last
        stage, the gripper closed around an object, the stage's progress at or above
        ``release_open`` (set) and the arm within ``done_within_m`` of the stage's goal."""
        rho, at = self._progress, self.cfg.release_open
        return (at is not None and not self.done and self.stage == self.num_stages
                and self.holding and rho is not None and rho >= at and self._near)

    @property
    def _near(self) -> bool:
        """The arm was within ``done_within_m`` of the stage's goal at the last chunk (True
        without the gate, or before a reading in this stage)."""
        return self._here is None or within(self._here, self.cfg.done_within_m)

    @property
    def hold_open(self) -> bool:
        """Whether the next chunk should keep the gripper open: ``open_until_m`` is set, a stage
        is active, the gripper holds nothing and the arm is farther than ``open_until_m`` from
        the stage's goal (unknown right after a switch: not held open)."""
        d = self.cfg.open_until_m
        return (d is not None and not self.done and not self.holding and self._here is not None
                and not within(self._here, d))

    @property
    def reopen(self) -> bool:
        """Whether the next chunk should open the gripper (``vls.steering.grasp_hold``): the
        stage decision on a gripper trigger (closed on nothing, or an object lost) was to retry
        (*reinforce*) and the fingers are still shut on nothing. A frozen policy that closed its
        gripper tends to stay in its carrying mode and never opens it again by itself."""
        return (not self.done and self._reopen and bool(self._gripper_closed)
                and (self._gripper_opening < self.cfg.held_opening or self._empty))

    @property
    def _gripper_closed(self) -> bool | None:
        """The last observed gripper value below ``gripper_threshold``; None before any."""
        if self._gripper_opening is None:
            return None
        return self._gripper_opening < self.cfg.gripper_threshold

    # -- feedback after a chunk -----------------------------------------------------------------
    def observe(self, reward: float | None, gripper: float | None = None, *,
                missed: bool = False, reward_here: float | None = None) -> StageDecision | None:
        """Report the executed chunk's stage reward (None/NaN if unavailable) and gripper value;
        ``missed``: the cameras saw the object of a closed, "holding" gripper left behind;
        ``reward_here``: the stage's reward of the arm staying where it is now, for
        ``done_within_m`` (None: the chunk's reward stands in).

        Returns the decision taken when a trigger fired, else None.
        """
        weight_used, stage_before = self.guidance_weight, self.stage
        reward = None if reward is None or not math.isfinite(float(reward)) else float(reward)
        triggers: list[tuple[str, str]] = []
        if gripper is not None:
            was_closed, was_opening = self._gripper_closed, self._gripper_opening
            self._gripper_opening = float(gripper)
            closed = self._gripper_closed
            if not closed:
                self._reopen = self._empty = False
            if self.cfg.gripper_trigger and was_closed is not None and closed != was_closed:
                triggers.append(("gripper", "gripper closed" if closed else "gripper opened"))
            elif (self.cfg.gripper_trigger and was_closed and closed
                  and was_opening >= self.cfg.held_opening > self._gripper_opening):
                triggers.append(("object_lost", "the closed gripper lost the object it held"))
        if missed and self.holding:
            self._empty = True
            triggers.insert(0, ("object_lost", "the cameras saw the grasped object left behind"))
        if reward is not None and not self.done:
            if self._base is None:
                self._base = reward
            self._progress = normalized_progress(reward, self._base)
            here = reward if reward_here is None or not math.isfinite(reward_here) else reward_here
            self._here = here
            if self.cfg.done_within_m is not None:
                self._progress = 1.0 if self._near else min(self._progress, self._upper_threshold)
            crossing = self._threshold_trigger(self._progress)
            if crossing is not None:
                triggers.append(crossing)
        rho_observed = self._progress if reward is not None else None
        decision, source = None, None
        if triggers and not self.done:
            trigger, reason = triggers[0]  # a gripper event outranks a reward crossing
            decision, source = self._decide(trigger, reason, reward)
            self._apply(decision, trigger)
            if decision.action == "reinforce" and trigger in ("gripper", "object_lost"):
                self._reopen = self.stage != 0
        self.trace.append({
            "chunk": self._chunks, "stage": stage_before, "reward": reward,
            "progress": rho_observed, "near_goal": self._near if reward is not None else None,
            "guidance_weight": weight_used, "triggers": [r for _, r in triggers],
            "decision": None if decision is None else _trace_decision(decision),
            "decided_by": source,
            "next_stage": self.stage, "guidance_on": self.guidance_on,
            "queries_used": self.queries_used,
        })
        self._chunks += 1
        return decision

    @property
    def _upper_threshold(self) -> float:
        """The progress above which ``reward_high`` fires (``r_high``, or the single threshold)."""
        cfg = self.cfg
        if cfg.switching == "single" and cfg.single_threshold is not None:
            return cfg.single_threshold
        return cfg.r_high

    def _threshold_trigger(self, rho: float) -> tuple[str, str] | None:
        cfg = self.cfg
        if cfg.switching == "schmitt":
            if not self._latch and rho > cfg.r_high:
                self._latch = True
                return "reward_high", f"reward rose above {cfg.r_high:.0%}"
            if self._latch and rho < cfg.r_low:
                self._latch = False
                return "reward_low", f"reward dropped below {cfg.r_low:.0%}"
            return None
        theta = self._upper_threshold
        above = rho > theta
        if above != self._latch:
            self._latch = above
            if above:
                return "reward_high", f"reward rose above {theta:.0%}"
            return "reward_low", f"reward dropped below {theta:.0%}"
        return None

    def _decide(self, trigger: str, reason: str, reward: float | None):
        if self.stage_query is not None and self.queries_used < self.cfg.max_vlm_queries:
            query = StageQuery(
                trigger=trigger, reason=reason, current_stage=self.stage,
                num_stages=self.num_stages, chunk_index=self._chunks, reward=reward,
                normalized_reward=self._progress, gripper_closed=self._gripper_closed,
                gripper_opening=self._gripper_opening, queries_used=self.queries_used,
            )
            self.queries_used += 1
            try:
                return as_decision(self.stage_query(query), self.stage), "vlm"
            except Exception as exc:  # a failing VLM must not end the episode
                logger.warning("stage query failed (%s: %s); deciding by Eq. 9",
                               type(exc).__name__, exc)
        elif self.stage_query is not None:
            logger.info("stage-query budget of %d spent; deciding %r by Eq. 9",
                        self.cfg.max_vlm_queries, reason)
        return self._fallback(trigger, reason), "fallback"

    def _fallback(self, trigger: str, reason: str) -> StageDecision:
        here = self.stage
        if self.cfg.fallback == "maintain":
            return StageDecision("maintain", stage=here, guidance_on=self.guidance_on)
        if trigger == "reward_high" or reason == "gripper closed":  # past S: every stage done
            return StageDecision("advance", stage=here + 1, guidance_on=True,
                                 evidence=f"Eq. 9: {reason}")
        if trigger == "reward_low":
            return StageDecision("reinforce", stage=here, guidance_on=True,
                                 evidence=f"Eq. 9: {reason}")
        if trigger == "object_lost":  # back to the stage before, which picked the object up
            return StageDecision("reinforce", stage=max(here - 1, 1), guidance_on=True,
                                 evidence=f"Eq. 9: {reason}")
        return StageDecision("maintain", stage=here, guidance_on=self.guidance_on,
                             evidence=f"Eq. 9: {reason}")

    def _apply(self, d: StageDecision, trigger: str) -> None:
        if d.done:
            self._switch(0)
            return
        if d.action == "advance":
            target = d.stage if d.stage is not None and d.stage != self.stage else self.stage + 1
            self._switch(0 if target > self.num_stages else target)
        elif d.action == "reinforce":
            stage = d.stage if d.stage is not None and 1 <= d.stage <= self.num_stages else self.stage
            if trigger != "reward_low" or stage != self.stage:
                self._rebase()  # a new attempt: progress counts from where the arm is now
            self.stage = stage
        elif d.stage is not None and d.stage != self.stage and 1 <= d.stage <= self.num_stages:
            self._switch(d.stage)  # "maintain" naming another stage still moves there
        if self.stage != 0:
            self.guidance_on = bool(d.guidance_on)

    def _switch(self, stage: int) -> None:
        self.stage = stage
        self._reopen = False
        self._rebase()
        if stage == 0:
            self.guidance_on = False

    def _rebase(self) -> None:
        self._base, self._progress, self._latch, self._here = None, None, False, None


def _trace_decision(d: StageDecision) -> dict:
    """A decision as its trace row holds it: the dataclass's fields without the model's ``raw``
    reply (the transcript keeps that)."""
    row = asdict(d)
    row.pop("raw", None)
    return row

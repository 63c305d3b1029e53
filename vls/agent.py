"""The agent: one object that turns observations into chunk decisions (VLS Algorithm 1).

``vls run`` (the world's live observations), ``vls replay`` (recorded observations, no
simulator) and the base evaluation (``method="base"``) all drive this one agent; none of them
repeats a decision::

    agent = SteeredAgent(cfg, policy, vlm, world.action_space)
    notes = agent.start(instruction, look, objects, geom_to_object, stage_image=..., look_again=...)
    while not done:
        decision = agent.act(obs, chunk_index, chunk_seed(seed, chunk_index))
        for i, action in enumerate(decision.chunk[:agent.n_exec]):
            obs = world.step(agent.action_to_send(decision, action, world.last_sent()))
        observed = agent.observe(decision, gripper=world.gripper_opening(obs))

``start`` perceives the first look (keypoints of every camera fused, the first camera's image
annotated) and asks the VLM for the stage reward programs through the sandbox (on failure the
agent runs unsteered and says why in the notes). ``act`` samples one chunk from the frozen
policy, steered by the current stage's program with the controller's guidance weight and grasp
hold. ``observe`` feeds the chosen chunk's reward and the gripper state to the controller
(adaptive guidance, Schmitt-trigger stage switching, VLM stage queries through
``stage_image``), and looks again through ``look_again`` when a retried grasp starts
(``RunConfig.reperceive_on_retry``), when a new stage starts (``RunConfig.reperceive_on_stage``:
the keypoints follow the objects, a drawer just opened among them) and, with
``controller.track_held``, when a grasp closes (the held object) and once the hand has lifted
(``controller.lift_check_m``: did it rise too?).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from perception.pipeline import Keypoints, perceive
from sim.world import ROBOT_AT_ORIGIN, ActionSpace, RobotBase
from vls.run_config import RunConfig

logger = logging.getLogger(__name__)


@dataclass
class Look:
    """What the cameras saw at one moment: ``frames`` {camera: {"rgb" (H, W, 3) uint8, "depth"
    (H, W) m, "seg" (H, W) int32}} and ``cameras`` {camera: params with ``K`` (3, 3) and
    ``T_world_cam`` (4, 4)}, first camera first."""

    frames: dict[str, dict[str, np.ndarray]]
    cameras: dict[str, Any]


@dataclass
class ChunkDecision:
    """One chunk as the agent chose it.

    index, seed: chunk number in the episode and its sampler seed. stage: the controller's stage
    (0 = unsteered or every stage done); score_stage: the stage whose program scored the chunk.
    guidance_weight: the controller's unitless weight in [0, 1]; lam = weight · λ_max, the λ
    used. hold, hold_goal: grasp-hold weight and goal. open_gripper: execute it with the
    gripper commanded open (a retried grasp). result: the sampler's ``SteeringResult``.
    chunk: ``(T, D)`` float64 actions; traj: ``(T, 3)`` the chosen EE trajectory; ms: sampling
    time. start: the entry execution begins at (``RunConfig.overlap_steps`` for a chunk
    computed while the previous one executed: its first entries were that one's last; else 0).
    """

    index: int
    seed: int
    stage: int
    score_stage: int
    guidance_weight: float
    lam: float
    hold: float
    hold_goal: str
    open_gripper: bool
    result: Any
    chunk: np.ndarray
    traj: np.ndarray
    ms: float
    start: int = 0


@dataclass
class Observed:
    """What ``observe`` did: the controller's ``decision`` (None when nothing triggered), its
    trace ``event`` (with the stage-query ``image`` when the VLM was asked), and a new ``look``
    with its keypoints when the agent looked again."""

    decision: Any = None
    event: dict[str, Any] | None = None
    look: Look | None = None
    keypoints: Keypoints | None = None


@dataclass
class EpisodeStart:
    """What ``start`` produced: keypoints, the annotated image, the program's source and
    stages (None / [] when unsteered), its repair attempts, and notes for the summary."""

    keypoints: Keypoints
    annotated: np.ndarray
    source: str | None
    stages: list[str]
    attempts: int
    notes: list[str] = field(default_factory=list)


def uses_rewards(steering) -> bool:
    """Whether a (method-resolved) steering config needs reward programs at all."""
    return steering.guidance or steering.fk or steering.batch_size > 1


def grasp_hold_for(steering, controller) -> tuple[float, str]:
    """(weight, goal) of the grasp-hold reward for the next chunk: ``steering.grasp_hold`` with
    goal "open" while the controller wants the held object let go over the goal (``release``),
    "closed" while it wants the gripper kept closed (``keep_closed``), "open" while it wants it
    reopened for a new grasp (``reopen``) or kept open on the way to a grasp (``hold_open``),
    else weight 0 (also without a controller)."""
    if controller is not None and controller.release:
        return steering.grasp_hold, "open"
    if controller is not None and controller.keep_closed:
        return steering.grasp_hold, "closed"
    if controller is not None and (controller.reopen or controller.hold_open):
        return steering.grasp_hold, "open"
    return 0.0, "closed"


HELD_RADIUS_M = 0.12  # an object whose centre is this close to the hand can be the one it holds
LEFT_BEHIND_RISE = 0.5  # a held object rises with the hand; one that rose less than this share did not


@dataclass
class Held:
    """The object a closed gripper holds, as the cameras saw it (``ControllerConfig.track_held``).

    label: the object whose centre was nearest the hand at the grasp (None: none within
    ``HELD_RADIUS_M``). offset: ``(3,)`` its centre minus the hand, m (zeros without a label).
    grasp_ee, grasp_centre: ``(3,)`` the hand and the object's centre when the grasp was seen.
    lift_checked: the lift check (``ControllerConfig.lift_check_m``) was done.
    """

    label: str | None
    offset: np.ndarray
    grasp_ee: np.ndarray
    grasp_centre: np.ndarray | None
    lift_checked: bool = False

    @classmethod
    def seen(cls, centres: dict[str, np.ndarray], ee: np.ndarray) -> Held:
        """The object nearest the hand ``ee (3,)`` among ``centres`` {label: (3,)}, if in reach."""
        dist = {k: float(np.linalg.norm(np.asarray(c) - ee)) for k, c in centres.items()}
        label = min(dist, key=dist.get, default=None)
        if label is None or dist[label] > HELD_RADIUS_M:
            return cls(None, np.zeros(3), ee.copy(), None)
        centre = np.asarray(centres[label], dtype=np.float64)
        return cls(label, centre - ee, ee.copy(), centre)

    def left_behind(self, centre: np.ndarray, ee: np.ndarray) -> bool:
        """Whether the object, now at ``centre (3,)`` with the hand at ``ee (3,)``, rose less than
        ``LEFT_BEHIND_RISE`` of the hand's rise since the grasp."""
        rise = float(ee[2] - self.grasp_ee[2])
        return float(centre[2] - self.grasp_centre[2]) < LEFT_BEHIND_RISE * rise


def action_adapter(space: ActionSpace, device: str, kinematics: str = "batched"):
    """The ``actions (B, T, D) -> EE trajectory (B, T, 3)`` adapter a world's action space
    declares: forward kinematics of its arm (``kinematics``: "batched" or "pk", see
    ``RunConfig``), or the cumulative sum of EE deltas (origin set per chunk from
    ``obs["ee_pos"]``)."""
    from vls.policies.adapters import EEDeltaToTrajectory, JointToEETrajectory

    if space.kind == "joint_targets":
        return JointToEETrajectory(device, urdf_path=space.urdf_path, ee_link=space.ee_link,
                                   kinematics=kinematics)
    return EEDeltaToTrajectory(np.zeros(3), device, scale=space.delta_scale)


class SteeredAgent:
    """Policy, action adapter, reward program, keypoints, sampler and controller of an episode.

    cfg: the run config (method, steering, controller, perception, retries). policy: a loaded
    frozen policy. vlm: a ``rewards.vlm`` client (None when the method needs no rewards).
    space: the world's ``ActionSpace``; it must match the policy's action size.
    want_program: ask the VLM for programs even when the method needs none (a what-if replay of
    a steered recording under ``base`` still scores its chunks); default: when it needs them.
    """

    def __init__(self, cfg: RunConfig, policy, vlm, space: ActionSpace, *, device: str = "cpu",
                 adapter=None, want_program: bool | None = None) -> None:
        from vls.steering import resolve_method

        if policy.action_dim != space.dim:
            raise ValueError(f"the policy acts in {policy.action_dim} dimensions but the world's "
                             f"{space.kind} actions have {space.dim}; use a policy trained for this world")
        self.cfg, self.policy, self.vlm, self.space, self.device = cfg, policy, vlm, space, device
        self.adapter = adapter if adapter is not None else action_adapter(space, device, cfg.kinematics)
        self.steer_cfg, self.ctrl_cfg = resolve_method(cfg.method, cfg.steering, cfg.controller)
        self.base_cfg, _ = resolve_method("base", cfg.steering, cfg.controller)
        self.n_exec = cfg.action_steps or policy.n_action_steps
        if not 1 <= self.n_exec <= policy.horizon:
            raise ValueError(f"action_steps={self.n_exec} must be in [1, the policy's chunk horizon "
                             f"{policy.horizon}]")
        self.want_program = uses_rewards(self.steer_cfg) if want_program is None else want_program
        from vls.methods import plugin_sampler

        # a plug-in method (vls.methods: gpc, hybrid, fm-steer, resvla) samples its own way; its
        # frozen extra parts load once per process; None = every other method, which use steer
        self.plugin = plugin_sampler(cfg, policy, device)
        self.overlap = cfg.overlap_steps
        if self.overlap and self.overlap + self.n_exec > policy.horizon:
            raise ValueError(f"overlap_steps={self.overlap} + {self.n_exec} executed actions exceed the "
                             f"policy's chunk horizon {policy.horizon}")
        if self.overlap and self.plugin is not None:
            raise ValueError(f"overlap_steps needs the steering sampler; method {cfg.method!r} "
                             "samples its own way")
        self.previous: ChunkDecision | None = None  # the chunk executing while the next is computed
        self.held: Held | None = None  # what the closed gripper holds (track_held)
        self.program = None
        self.controller = None
        self.kp: Keypoints | None = None

    @property
    def steered(self) -> bool:
        """Whether chunks are steered (a program was accepted and the method uses it)."""
        return self.program is not None and uses_rewards(self.steer_cfg)

    # ------------------------------------------------------------------------------ episode
    def start(self, instruction: str, look: Look, objects: dict[str, str],
              geom_to_object: dict[int, str], *, stage_image: Callable[[], np.ndarray],
              look_again: Callable[[], Look],
              robot_base: RobotBase = ROBOT_AT_ORIGIN) -> EpisodeStart:
        """Perceive the first look, generate the reward programs and set up the controller.
        ``robot_base``: the world's (directions in the instruction are the robot's)."""
        from perception.annotate import annotate
        from rewards.vlm import RewardGenerationFailed, RewardRequest
        from vls.controller import StageController

        self.instruction, self.objects, self.geom_to_object = instruction, objects, geom_to_object
        self._look_again, self._stage_image = look_again, stage_image
        kp = self._perceive(look)
        notes = [f"perception found no keypoints for {name!r}: {why}" for name, why in kp.missing.items()]
        annotated = annotate(look.frames[kp.camera]["rgb"], kp.pixels, masks=kp.masks)
        self.kp, self.annotated = kp, annotated
        self.kp_t = torch.as_tensor(np.asarray(kp.xyz), dtype=torch.float32, device=self.device)
        self.centres = dict(kp.centres)  # each object's latest centre estimate
        self.program, self.stage_names, source, attempts = None, [], None, 0
        if self.want_program and not len(kp.xyz):
            notes.append("perception found no keypoints, episode ran unsteered")
            logger.warning(notes[-1])
        elif self.want_program and self.vlm is not None:
            self.vlm.new_transcript()
            try:
                resp = self.vlm.generate_rewards(RewardRequest(
                    instruction, kp.xyz, kp.labels, annotated, horizon=self.policy.horizon,
                    centres=kp.centres, extents=kp.extents, robot_base=list(robot_base.position),
                    robot_yaw=robot_base.yaw))
                self.program, self.stage_names = resp.program, list(resp.stages)
                source, attempts = resp.source, resp.attempts
            except RewardGenerationFailed as exc:
                notes.append(f"reward generation failed, episode ran unsteered: {exc}")
                logger.warning(notes[-1])
        self.controller = (StageController(self.ctrl_cfg, self.program.num_stages, stage_query=self._ask)
                           if self.steered else None)
        return EpisodeStart(kp, annotated, source, list(self.stage_names), attempts, notes)

    def _perceive(self, look: Look) -> Keypoints:
        return perceive(look.frames, look.cameras, self.cfg.perception, objects=self.objects,
                        geom_to_object=self.geom_to_object)

    def _ask(self, q):
        from rewards.vlm import StageRequest

        self._asked = self._stage_image()
        return self.vlm.stage_query(StageRequest(
            self.instruction, self.stage_names, q.current_stage, q.trigger, q.normalized_reward,
            q.gripper_closed, q.gripper_opening, labels=list(self.kp.labels),
            initial_image=self.annotated, current_image=self._asked,
            held_opening=self.ctrl_cfg.held_opening))

    def transcript(self) -> list[dict[str, Any]]:
        """Every VLM exchange of the episode (reward generation, repairs, stage queries)."""
        return self.vlm.transcript.to_dicts() if self.vlm is not None and self.want_program else []

    # ------------------------------------------------------------------------------ chunks
    def act(self, obs: dict[str, np.ndarray], index: int, seed: int) -> ChunkDecision:
        """Sample chunk ``index`` from observation ``obs`` with sampler seed ``seed`` (with
        ``overlap_steps``, after the actions the previous chunk executes meanwhile)."""
        from vls.steering import steer
        from vls.steering.grasp_hold import grasp_hold_reward

        c = self.controller
        stage = c.stage if c else 0
        weight = c.guidance_weight if c else 0.0
        program = self.program if self.steered else None
        score_stage = stage or (program.num_stages if program is not None else 0)
        hold, hold_goal = grasp_hold_for(self.steer_cfg, c)
        steer_cfg = self.steer_cfg if program is not None else self.base_cfg
        reward_fn = action_reward = None
        if program is not None:
            kp_t = self.kp_t

            # the held object's path (ControllerConfig.track_held), else the hand's
            shift = (None if self.held is None else
                     torch.as_tensor(self.held.offset, dtype=torch.float32, device=self.device))

            def reward_fn(traj):
                return program.reward(score_stage, kp_t, traj if shift is None else traj + shift.to(traj.dtype))
            if hold > 0:
                sp = self.space
                action_reward = grasp_hold_reward(hold, hold_goal, index=sp.gripper_index,
                                                  open_cmd=sp.gripper_open, closed_cmd=sp.gripper_closed)
        if self.space.kind == "ee_delta":
            self.adapter.set_origin(np.asarray(obs["ee_pos"], dtype=np.float64))
        gen = torch.Generator(device=self.device).manual_seed(int(seed))
        t0 = time.perf_counter()
        cond = self.policy.encode(obs)
        sample = steer if self.plugin is None else self.plugin  # a plug-in: steer's inputs + obs, index
        extra = {} if self.plugin is None else {"obs": obs, "index": index}
        prev, start = self.previous, 0
        if self.overlap and prev is not None:
            end = prev.start + self.n_exec
            extra["prefix"] = torch.as_tensor(prev.chunk[end - self.overlap:end], device=self.device)
            start = self.overlap
        res = sample(self.policy, cond, reward_fn, self.adapter if program is not None else None,
                     steer_cfg, guidance_weight=weight, generator=gen, action_reward=action_reward, **extra)
        ms = 1000.0 * (time.perf_counter() - t0)
        self.previous = ChunkDecision(
            index=index, seed=int(seed), stage=stage, score_stage=score_stage,
            guidance_weight=float(weight), lam=float(weight * steer_cfg.lambda_max), hold=hold,
            hold_goal=hold_goal, open_gripper=bool(self.cfg.open_on_retry and c is not None and c.reopen),
            result=res, chunk=res.chunk.detach().cpu().numpy().astype(np.float64),
            traj=self.trajectory(res), ms=ms, start=start)
        return self.previous

    def trajectory(self, res) -> np.ndarray:
        """EE trajectory ``(T, 3)`` of the chosen particle (through the adapter when not scored)."""
        if res.traj is not None:
            return res.traj[res.best_index].detach().cpu().numpy()
        with torch.no_grad():
            return self.adapter(res.chunk[None].float())[0].detach().cpu().numpy()

    def action_to_send(self, decision: ChunkDecision, action: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """The action executed for ``action`` of ``decision``: joint targets moved at most
        ``max_joint_step`` from ``previous`` (the last sent), the gripper opened on a retry."""
        a = self.space.limit_joint_step(action, previous, self.cfg.max_joint_step)
        return self.space.open_gripper(a) if decision.open_gripper else a

    def observe(self, decision: ChunkDecision, gripper: float, ee: np.ndarray | None = None) -> Observed:
        """Feed the executed chunk's reward and the gripper opening (0 closed .. 1 open) to the
        controller, with the hand at ``ee (3,)``. The agent looks again (at most once per chunk)
        when a retried grasp starts, when a new stage starts (``reperceive_on_stage``), and with
        ``track_held``: when a grasp closes, to take the
        held object and its offset from the hand; and once the hand has lifted ``lift_check_m``,
        to see whether the object rose with it (if not, the controller hears ``missed``)."""
        c = self.controller
        if c is None:
            return Observed()
        self._asked = None
        out = Observed()
        ee = None if ee is None else np.asarray(ee, dtype=np.float64)
        missed = self._check_lift(out, ee) if c.holding and self.held is not None else False
        retrying, stage = c.reopen, c.stage
        gated = self.ctrl_cfg.done_within_m is not None or self.ctrl_cfg.open_until_m is not None
        here = self._reward_here(decision, ee) if gated else None
        verdict = c.observe(decision.result.reward, gripper=gripper, missed=missed, reward_here=here)
        out.decision = verdict
        if self.cfg.reperceive_on_retry and c.reopen and not retrying and out.look is None:
            self._look(out, follow=True)
        if not c.holding:
            self.held = None
        elif self.ctrl_cfg.track_held and self.held is None and ee is not None and out.look is None:
            self.held = Held.seen(self._look(out).centres, ee)
            logger.debug("holding %s: its centre is %s m from the hand", self.held.label,
                         np.round(self.held.offset, 3).tolist())
        if self.cfg.reperceive_on_stage and c.stage not in (0, stage):
            self._follow_scene(out)
        if verdict is not None:
            out.event = dict(c.trace[-1])
            if self._asked is not None:
                out.event["image"] = self._asked
        return out

    def _reward_here(self, decision: ChunkDecision, ee: np.ndarray | None) -> float | None:
        """The scored stage's reward of staying where the hand ``ee (3,)`` is now (a chunk of
        ``T`` copies of it, shifted to the held object's centre as the chunks are): how near
        the stage's goal the arm *is*, where the chunk's own reward says how near it plans to
        get (``ControllerConfig.done_within_m``, ``open_until_m``). None without a program or a
        hand position."""
        if self.program is None or ee is None or not decision.score_stage:
            return None
        at = ee if self.held is None else ee + self.held.offset
        still = torch.as_tensor(np.broadcast_to(at, decision.traj.shape).copy(), dtype=torch.float32,
                                device=self.device)[None]
        with torch.no_grad():
            return float(self.program.reward(decision.score_stage, self.kp_t, still)[0])

    def _look(self, out: Observed, *, follow: bool = False) -> Keypoints:
        """Look again into ``out``. ``follow``: the objects' latest centres (and the keypoints that
        follow them) take what it saw -- for a new grasp, not while an object is carried (its
        keypoints would rise with the hand and move the goals the programs derive from them)."""
        out.look = self._look_again()
        out.keypoints = self._perceive(out.look)
        if follow:
            self._follow(out.keypoints.centres)
        return out.keypoints

    def _follow_scene(self, out: Observed) -> None:
        """A new stage (``RunConfig.reperceive_on_stage``): the keypoints of every object but the
        held one follow what the cameras see now (this chunk's look when it had one: at most one
        look a chunk). The held object's keypoints stay: they would rise with the hand."""
        kp = out.keypoints if out.look is not None else self._look(out)
        held = self.held.label if self.held is not None else None
        self._follow({k: v for k, v in kp.centres.items() if k != held})

    def _follow(self, centres: dict[str, np.ndarray]) -> None:
        """Take ``centres`` {label: (3,)} as the objects' latest; the keypoints follow them."""
        self.centres.update(centres)
        self.kp_t = self.followed_keypoints()

    def _check_lift(self, out: Observed, ee: np.ndarray | None) -> bool:
        """The lift check (``ControllerConfig.lift_check_m``): True when the held object was seen
        left behind by the lifted hand. Looks at most once per grasp."""
        h, rise = self.held, self.ctrl_cfg.lift_check_m
        if (rise is None or h.lift_checked or h.label is None or ee is None
                or ee[2] - h.grasp_ee[2] < rise):
            return False
        h.lift_checked = True
        centre = self._look(out).centres.get(h.label)
        if centre is None:  # not seen (hidden by the hand): no verdict
            return False
        centre = np.asarray(centre, dtype=np.float64)
        logger.debug("lift check: the hand rose %.3f m, %s %.3f m", ee[2] - h.grasp_ee[2], h.label,
                     centre[2] - h.grasp_centre[2])
        if h.left_behind(centre, ee):
            logger.info("the lifted hand left %s behind: the grasp missed", h.label)
            self._follow({h.label: centre})  # the new grasp goes where it lies now
            return True
        return False

    def followed_keypoints(self) -> torch.Tensor:
        """(K, 3): the first look's keypoints moved with each object's latest centre estimate."""
        from perception.keypoints import follow_centres

        xyz = follow_centres(self.kp.xyz, list(self.kp.labels), self.kp.centres, self.centres)
        return torch.as_tensor(xyz, dtype=torch.float32, device=self.device)

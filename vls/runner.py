"""The closed-loop episode runner (``vls run``): VLS Algorithm 1 around a frozen policy in the world.

One episode::

    scene (task, perturbation, seed) ──▶ perception: keypoints of the front and wrist
        cameras fused + the front image annotated
        ──▶ VLM: stage-wise reward programs, through the sandbox (repair loop; on failure the
            episode runs unsteered and says so)
        ──▶ per chunk c: observation ──▶ steered (or base) sampling with generator seed
            chunk_seed(seed, c) ──▶ execute the first n actions ──▶ controller: adaptive λ,
            Schmitt trigger, VLM stage queries (≤ max_vlm_queries)
        ──▶ until success, a final failure (the wrong cube touched, a cube released on the wrong
            plate) or the step limit

Everything that decides an action is recorded (``vls.recording``) so ``vls replay`` can re-run
perception, rewards and the sampler offline and check that every chunk comes out identical.

Heavy parts (policy, FK adapter, VLM client with its sandbox workers) are built once per process
and reused across episodes (``parts_for``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import logging
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from perception.pipeline import PerceptionConfig
from rewards.vlm.config import VLMConfig
from vls.config import build_config, from_dict, load_yaml, save_config, to_dict
from vls.controller import ControllerConfig
from vls.steering.config import SteeringConfig

if TYPE_CHECKING:
    from vls.steering.grasp_hold import GripperGoal

logger = logging.getLogger(__name__)

SUMMARY_KEYS = ("seed", "success", "steps", "vlm_queries", "stages", "outcome", "chunk_ms_median", "error")


@dataclass
class VideoConfig:
    """The per-episode MP4: front camera with keypoints, chosen EE trajectory and stage drawn on."""

    enabled: bool = True
    camera: str = "front"
    width: int = 320
    height: int = 240
    scale: int = 2  # upscaling before drawing, so labels stay legible
    fps: float = 10.0

    def __post_init__(self) -> None:
        if self.width < 16 or self.height < 16 or self.scale < 1:
            raise ValueError(f"video needs width, height >= 16 and scale >= 1, got {self.width}x{self.height}x{self.scale}")
        if self.fps <= 0:
            raise ValueError(f"video.fps must be > 0, got {self.fps}")


@dataclass
class RunConfig:
    """Options of ``vls run`` (and of every episode of ``vls eval``).

    task / perturbation: names from ``sim.TASKS`` / ``sim.PERTURBATIONS``.
    instruction: what the VLM is told; "" = the task's default instruction. The simulator judges
        success against it (the object(s) it names become the task's targets), unless
        ``targets`` sets them explicitly ({"cube": "blue cube", "plate": "green plate"}).
    method: ``base``, ``vls``, an ablation or a baseline (``vls.steering.methods.METHODS``).
    policy: ``diffusion`` / ``flow`` (the bundled checkpoint ``<kind>_<task>``), a bundled name
        (``diffusion_touch_cube``) or a checkpoint folder.
    preset: a steering preset (``configs/steering/<name>.yaml``: ``tabletop``, tuned for this
        task world and the default, or the paper's Table 2 columns ``calvin``, ``libero_pro``,
        ``real_world``) applied under ``steering`` and ``controller``; "" = the dataclass
        defaults.
    episodes, seed: episode i uses seed ``seed + i`` for its scene and its sampler seeds.
    max_steps: control steps per episode (0 = the task's horizon).
    action_steps: actions executed per chunk (0 = the policy's ``n_action_steps``).
    threads: torch CPU threads (results are bit-identical only for the same count).
    record: write ``recording.h5`` (needed by ``vls replay``); transcript and keypoint PNG are
        always written when an output folder is given.
    max_joint_step: bound on how far each executed joint target may move from the previous one
        [rad per control step], the joint-speed limit of a position-controlled arm (default 0.1,
        1 rad/s; the scripted demonstrations move at most ~0.09); 0 = off. It applies to every
        method alike: a steered chunk whose first targets lie far from the arm (the first chunk
        of a carry, pulled to the plate) is then followed at that speed instead of in one swing
        that throws a held cube. Recordings keep the executed (limited) actions.
    reperceive_on_retry: when the controller starts retrying a grasp (``StageController.reopen``
        turns on: a grasp closed on nothing, an object lost), run perception again on the
        current frame and move each object's first-frame keypoints by the shift of its
        estimated centre since the first look (``perception.keypoints.follow_centres``). An
        object the new look misses (the arm above it hides it) keeps the centre of the latest
        look that saw it. Off = the first frame's keypoints for the whole episode.
    open_on_retry: while the controller retries a grasp (``StageController.reopen``), execute
        the chunk with the gripper commanded open (1), until the gripper is seen open. The
        reopening reward alone (``vls.steering.grasp_hold``, goal "open") did not open it: a
        frozen policy whose fingers have closed stays in its carrying mode. Off = the chunk's
        own gripper commands.
    """

    task: str = "touch_cube"
    instruction: str = ""
    method: str = "vls"
    policy: str = "diffusion"
    perturbation: str = "none"
    targets: dict[str, str] = field(default_factory=dict)
    preset: str = "tabletop"
    episodes: int = 1
    seed: int = 0
    device: str = "cpu"
    max_steps: int = 0
    action_steps: int = 0
    threads: int = 1
    record: bool = True
    max_joint_step: float = 0.1
    reperceive_on_retry: bool = True
    open_on_retry: bool = True
    video: VideoConfig = field(default_factory=VideoConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    # a distractor can hide an object from the camera: the episode goes on (unsteered when the
    # instruction's target is the hidden one) instead of crashing on ObjectNotFoundError. The
    # wrist camera sees what the arm hides from the front one when a retried grasp looks again.
    perception: PerceptionConfig = field(
        default_factory=lambda: PerceptionConfig(cameras=["front", "wrist"], on_missing="warn"))
    vlm: VLMConfig = field(default_factory=VLMConfig)

    def __post_init__(self) -> None:
        from sim import PERTURBATIONS, TASKS
        from vls.steering.methods import METHODS

        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; choose from {sorted(TASKS)}")
        if self.perturbation not in PERTURBATIONS:
            raise ValueError(f"unknown perturbation {self.perturbation!r}; choose from {sorted(PERTURBATIONS)}")
        if self.method not in METHODS:
            raise ValueError(f"unknown method {self.method!r}; choose from {sorted(METHODS)}")
        if not self.policy:
            raise ValueError("policy must be 'diffusion', 'flow', a bundled checkpoint name or a folder")
        if self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")
        if self.max_steps < 0 or self.action_steps < 0:
            raise ValueError("max_steps and action_steps must be >= 0 (0 = the task's / policy's default)")
        if self.threads < 1:
            raise ValueError(f"threads must be >= 1, got {self.threads}")
        if self.max_joint_step < 0:
            raise ValueError(f"max_joint_step must be >= 0 (0 = off), got {self.max_joint_step}")
        targets_for(self.task, self.instruction, self.targets)  # the instruction must name a target

    @property
    def checkpoint(self) -> str:
        """What ``load_policy`` gets: ``diffusion`` -> ``diffusion_<task>``; anything else as is."""
        return f"{self.policy}_{self.task}" if self.policy in ("diffusion", "flow") else self.policy


def build_run_config(file: str | Path | None = None, overrides: list[str] | None = None,
                     base: dict | None = None) -> RunConfig:
    """Defaults (or ``base``, e.g. a recorded config) <- YAML ``file`` <- ``--set`` overrides.

    A steering ``preset`` named in the file or the overrides fills ``steering`` and
    ``controller`` first, under the file's and the overrides' own values; a preset already
    resolved into ``base`` is not applied again.
    """
    from vls.config import parse_override
    from vls.steering.presets import load_preset

    data = to_dict(RunConfig()) if base is None else json.loads(json.dumps(base))
    named = data["preset"] if base is None else None  # the default preset, unless recorded
    if file is not None:
        named = load_yaml(file).get("preset", named)
    for text in overrides or []:
        path, value = parse_override(text)
        if path == ["preset"]:
            named = value
    if named:
        s, c = load_preset(str(named))
        data["steering"], data["controller"] = to_dict(s), to_dict(c)
    return build_config(RunConfig, file, overrides, base=data)


def chunk_seed(episode_seed: int, chunk_index: int) -> int:
    """Seed of the sampler's generator for chunk ``chunk_index`` of an episode (63-bit)."""
    return int(np.random.SeedSequence([int(episode_seed), int(chunk_index), 7]).generate_state(2, np.uint64)[0] >> 1)


def targets_for(task: str, instruction: str, explicit: dict[str, str] | None = None) -> dict[str, str] | None:
    """Task targets that make the simulator judge ``instruction``: the objects it names.

    ``explicit`` wins; an empty instruction keeps the task's defaults (None). Raises ValueError
    when the instruction names no object the task can target.
    """
    from rewards.vlm.errors import VLMCannotAnswer
    from rewards.vlm.instructions import parse_instruction
    from sim.tasks import get_task

    if explicit:
        return dict(explicit)
    if not instruction:
        return None
    tdef = get_task(task)
    candidates = sorted({name for names in tdef.ROLES.values() for name in names})
    try:
        parsed = parse_instruction(instruction, candidates)
    except VLMCannotAnswer as exc:
        raise ValueError(
            f"instruction {instruction!r} does not name a target of task {task!r} ({exc}); set the "
            f"targets explicitly, e.g. --set targets.cube='red cube' (candidates: {dict(tdef.ROLES)})"
        ) from None
    out: dict[str, str] = {}
    for name in (parsed.target, parsed.destination):
        if name is None:
            continue
        role = next((r for r, names in tdef.ROLES.items() if name in names and r not in out), None)
        if role is not None:
            out[role] = name
    if not out:
        raise ValueError(f"instruction {instruction!r} names no object task {task!r} can target")
    return out


def decided(env) -> bool:
    """The outcome is final: success, or the behavior is complete on some object (a cube was
    touched; a grasped cube was released on a plate), as in ``vls.policies.rollout``."""
    from vls.policies.rollout import valid_behavior

    return bool(env.success()) or valid_behavior(env.task.name, env.outcome())


# --------------------------------------------------------------------------------------- parts


@dataclass
class Parts:
    """What is expensive to build and the same for every episode of a run."""

    policy: Any
    adapter: Any
    vlm: Any  # rewards.vlm.VLMClient, or None when the method needs no rewards
    device: str


_PARTS: dict[str, Parts] = {}


def parts_for(cfg: RunConfig) -> Parts:
    """Policy, EE adapter and VLM client for ``cfg``, built once per process and cached."""
    key = json.dumps([cfg.checkpoint, cfg.device, to_dict(cfg.vlm)], sort_keys=True)
    if key not in _PARTS:
        import torch

        from rewards.vlm import make_vlm
        from vls.policies import load_policy
        from vls.policies.adapters import JointToEETrajectory

        torch.set_num_threads(cfg.threads)
        policy = load_policy(cfg.checkpoint, cfg.device)
        adapter = JointToEETrajectory(cfg.device)
        _PARTS[key] = Parts(policy=policy, adapter=adapter, vlm=make_vlm(cfg.vlm), device=cfg.device)
    return _PARTS[key]


def uses_rewards(steering: SteeringConfig) -> bool:
    """Whether a (method-resolved) steering config needs reward programs at all."""
    return steering.guidance or steering.fk or steering.batch_size > 1


# ------------------------------------------------------------------------------------- episode


def sample_chunk(policy, adapter, program, kp_t, obs: dict, stage: int, lam: float, steer_cfg: SteeringConfig,
                 seed: int, device: str, hold: float = 0.0, hold_goal: GripperGoal = "closed"):
    """One chunk from observation ``obs``: steered by ``program``'s stage ``stage`` reward when a
    program is given, else the frozen policy alone. Returns (SteeringResult, milliseconds).

    hold, hold_goal: weight and goal of the grasp-hold reward added to the stage reward
    (``grasp_hold_for``).
    The generator is seeded with ``seed`` on ``device``: the same inputs give the same chunk.
    """
    import torch

    from vls.steering import steer
    from vls.steering.grasp_hold import grasp_hold_reward

    reward_fn = action_reward = None
    if program is not None:
        def reward_fn(traj):
            return program.reward(stage, kp_t, traj)
        if hold > 0:
            action_reward = grasp_hold_reward(hold, hold_goal)
    gen = torch.Generator(device=device).manual_seed(int(seed))
    t0 = time.perf_counter()
    cond = policy.encode(obs)
    res = steer(policy, cond, reward_fn, adapter if program is not None else None, steer_cfg,
                lam=lam, generator=gen, action_reward=action_reward)
    return res, 1000.0 * (time.perf_counter() - t0)


def limit_joint_step(action: np.ndarray, previous: np.ndarray, max_step: float) -> np.ndarray:
    """``action (8,)`` with its 7 joint targets moved at most ``max_step`` [rad] from
    ``previous (7,)``, joint by joint; the gripper command is kept. ``max_step`` 0: unchanged."""
    if max_step <= 0:
        return action
    out = action.copy()
    out[:7] = previous + np.clip(action[:7] - previous, -max_step, max_step)
    return out


def commanded_open(action: np.ndarray) -> np.ndarray:
    """``action (8,)`` with the gripper command (the last entry) set to 1, open."""
    out = action.copy()
    out[-1] = 1.0
    return out


def grasp_hold_for(steer_cfg: SteeringConfig, controller) -> tuple[float, GripperGoal]:
    """(weight, goal) of the grasp-hold reward for the next chunk: ``steering.grasp_hold`` with
    goal "closed" while the controller wants the gripper kept closed (``keep_closed``), "open"
    while it wants it reopened for a new grasp (``reopen``), else weight 0 (also without a
    controller)."""
    if controller is not None and controller.keep_closed:
        return steer_cfg.grasp_hold, "closed"
    if controller is not None and controller.reopen:
        return steer_cfg.grasp_hold, "open"
    return 0.0, "closed"


def stage_request(instruction: str, stage_names: list[str], q, labels, annotated, image):
    """The VLM stage query for the controller's ``StageQuery`` ``q`` (same in run and replay)."""
    from rewards.vlm import StageRequest

    return StageRequest(instruction, stage_names, q.current_stage, q.trigger, q.normalized_reward,
                        q.gripper_closed, q.gripper_opening, labels=list(labels),
                        initial_image=annotated, current_image=image)


def selected_trajectory(res, adapter) -> np.ndarray:
    """EE trajectory ``(T, 3)`` of the chosen particle (through the adapter when not scored)."""
    import torch

    if res.traj is not None:
        return _np(res.traj[res.best_index])
    with torch.no_grad():
        return _np(adapter(res.chunk[None].float())[0])


def followed_keypoints(kp, centres: dict[str, list[float]], device: str):
    """(K, 3) tensor: the first look's keypoints ``kp`` moved with the object ``centres`` of
    later looks (each object's latest estimate; ``kp.centres`` where no later look saw it)."""
    import torch

    from perception.keypoints import follow_centres

    xyz = follow_centres(kp.xyz, list(kp.labels), kp.centres, centres)
    return torch.as_tensor(xyz, dtype=torch.float32, device=device)


def _record_perception(rec, step: int, env, kp, frames: dict, pcfg: PerceptionConfig) -> None:
    """Store one perception call (the frames it saw, their cameras, its keypoints) for replay."""
    cams = {name: env.camera(name, pcfg.width, pcfg.height) for name in frames}
    rec.add_perception(step, {n: dict(f) for n, f in frames.items()}, {n: _camera_dict(c, n) for n, c in cams.items()}, {
        "xyz": np.asarray(kp.xyz, np.float64), "labels": list(kp.labels), "pixels": np.asarray(kp.pixels),
        "objects": dict(kp.objects), "camera": kp.camera,
        "geom_to_object": {str(k): v for k, v in env.geom_to_object.items()},
    })


def _camera_dict(cam, name: str) -> dict[str, Any]:
    return {"name": name, "K": np.asarray(cam.K, np.float64), "T_world_cam": np.asarray(cam.T_world_cam, np.float64),
            "width": int(cam.width), "height": int(cam.height)}


def _np(t) -> np.ndarray:
    return t.detach().cpu().numpy()


@dataclass
class EpisodeResult:
    """One finished episode: its summary record, the recorder and the video frames."""

    record: dict[str, Any]
    recorder: Any
    video: Any
    annotated: np.ndarray | None
    transcript: list[dict[str, Any]]


def run_episode(cfg: RunConfig, seed: int, parts: Parts | None = None) -> EpisodeResult:
    """Run one closed-loop episode with scene and sampler seeds from ``seed``.

    ``result.record`` is the episode's row of summary.json: ``seed``, ``success``, ``steps``
    (control steps executed), ``vlm_queries`` (every request sent to the VLM: reward generation
    with its repairs, plus stage queries), ``stages`` (the stage of each chunk with repeats
    collapsed, 0 = every stage done; empty when unsteered), ``outcome`` (``env.outcome()``),
    ``chunk_ms_median`` (sampling time per chunk), ``error`` (None here), and ``steered``,
    ``chunks``, ``instruction``, ``notes`` (e.g. why it ran unsteered).
    """
    import torch

    from perception.annotate import annotate
    from perception.pipeline import perceive_env
    from rewards.vlm import RewardGenerationFailed, RewardRequest
    from sim import make_env
    from vls.controller import StageController
    from vls.recording import EpisodeRecorder
    from vls.steering import resolve_method
    from vls.video import EpisodeVideo, draw_overlay

    parts = parts or parts_for(cfg)
    torch.set_num_threads(cfg.threads)
    policy, adapter, device = parts.policy, parts.adapter, parts.device
    targets = targets_for(cfg.task, cfg.instruction, cfg.targets)
    env = make_env(cfg.task, cfg.perturbation, seed, targets=targets)
    instruction = cfg.instruction or env.task.instruction
    steer_cfg, ctrl_cfg = resolve_method(cfg.method, cfg.steering, cfg.controller)
    base_cfg, _ = resolve_method("base", cfg.steering, cfg.controller)
    n_exec = cfg.action_steps or policy.n_action_steps
    if n_exec > policy.horizon:
        raise ValueError(f"action_steps={n_exec} exceeds the policy's chunk horizon {policy.horizon}")
    max_steps = cfg.max_steps or env.task.horizon
    rec = EpisodeRecorder({
        "config": to_dict(cfg), "seed": int(seed), "task": cfg.task, "instruction": instruction,
        "method": cfg.method, "perturbation": cfg.perturbation, "targets": dict(env.task.targets),
        "checkpoint": cfg.checkpoint, "policy_kind": policy.kind, "horizon": int(policy.horizon),
        "action_steps": int(n_exec), "max_steps": int(max_steps), "threads": cfg.threads,
        "steering": to_dict(steer_cfg), "controller": to_dict(ctrl_cfg), "objects": dict(env.objects),
    })
    video = EpisodeVideo(cfg.video.fps) if cfg.video.enabled else None
    notes: list[str] = []

    # 1. perception on the first frame
    kp, frames = perceive_env(env, cfg.perception)
    notes.extend(f"perception found no keypoints for {name!r}: {why}" for name, why in kp.missing.items())
    _record_perception(rec, 0, env, kp, frames, cfg.perception)
    annotated = annotate(frames[kp.camera]["rgb"], kp.pixels, masks=kp.masks)
    kp_t = torch.as_tensor(np.asarray(kp.xyz), dtype=torch.float32, device=device)
    centres = dict(kp.centres)  # each object's latest centre estimate (reperceive_on_retry)

    # 2. reward programs
    program, stage_names = None, []
    vlm = parts.vlm if uses_rewards(steer_cfg) else None
    if vlm is not None:
        vlm.new_transcript()
        try:
            resp = vlm.generate_rewards(RewardRequest(instruction, kp.xyz, kp.labels, annotated,
                                                      horizon=policy.horizon, centres=kp.centres))
            program, stage_names = resp.program, list(resp.stages)
            rec.programs.append({"source": resp.source, "stages": stage_names, "attempts": resp.attempts,
                                 "num_stages": int(program.num_stages)})
        except RewardGenerationFailed as exc:
            notes.append(f"reward generation failed, episode ran unsteered: {exc}")
            logger.warning("seed %d: %s", seed, notes[-1])
    steered = program is not None

    # 3. controller with VLM stage queries (the current image is recorded for replay)
    vid = cfg.video
    stage_images: list[np.ndarray] = []

    def current_rgb() -> np.ndarray:
        return env.render(camera=kp.camera, width=cfg.perception.width, height=cfg.perception.height,
                          modalities=("rgb",))["rgb"]

    def ask(q) -> Any:
        image = current_rgb()
        stage_images.append(image)
        return vlm.stage_query(stage_request(instruction, stage_names, q, kp.labels, annotated, image))

    controller = (StageController(ctrl_cfg, program.num_stages, lambda_max=steer_cfg.lambda_max, stage_query=ask)
                  if steered else None)

    # 4. chunks
    obs = env.observation()
    joints = np.asarray(obs["qpos"], dtype=np.float64)  # the last joint target sent (or the arm)
    step, chunk_i, chunk_ms, stages_seen = 0, 0, [], []
    while step < max_steps and not decided(env):
        stage = controller.stage if controller else 0
        lam = controller.lam if controller else 0.0
        score_stage = stage or (program.num_stages if steered else 0)
        seed_c = chunk_seed(seed, chunk_i)
        hold, hold_goal = grasp_hold_for(steer_cfg, controller)
        res, ms = sample_chunk(policy, adapter, program, kp_t, obs, score_stage, lam,
                               steer_cfg if steered else base_cfg, seed_c, device, hold, hold_goal)
        chunk_ms.append(ms)
        chunk = _np(res.chunk).astype(np.float64)
        traj = selected_trajectory(res, adapter)
        if controller:
            stages_seen.append(stage)
        rec.add_chunk({
            "index": chunk_i, "step": step, "seed": seed_c, "stage": stage, "score_stage": score_stage,
            "lam": float(lam), "grasp_hold": hold, "grasp_goal": hold_goal, "steered": steered, "obs": {k: np.asarray(v) for k, v in obs.items()},
            "chunk": chunk, "particles": _np(res.particles), "best_index": int(res.best_index),
            "rewards": _np(res.rewards), "weights": _np(res.weights),
            "traj": None if res.traj is None else _np(res.traj), "selected_traj": traj,
            "reward": float(res.reward) if steered else None, "trace": {k: _np(v) for k, v in res.trace.items()},
            "warnings": list(res.warnings), "ms": chunk_ms[-1],
        })
        open_gripper = cfg.open_on_retry and controller is not None and controller.reopen
        for a in chunk[:n_exec]:
            a = limit_joint_step(a, joints, cfg.max_joint_step)
            if open_gripper:
                a = commanded_open(a)
            if video is not None:
                rgb = env.render(camera=vid.camera, width=vid.width, height=vid.height, modalities=("rgb",))["rgb"]
                cam = env.camera(vid.camera, vid.width, vid.height)
                stage_txt = f"stage {stage}/{program.num_stages}" if steered else "unsteered"
                video.add(draw_overlay(rgb, cam.K, cam.T_world_cam, keypoints=_np(kp_t), trajectory=traj,
                                       lines=[f"{cfg.method} | {stage_txt} | lambda {lam:.1f}",
                                              f"step {step} chunk {chunk_i}"], scale=vid.scale))
            rec.add_step(obs, a, {"qpos": env.data.qpos.copy(), "qvel": env.data.qvel.copy(), "ctrl": env.data.ctrl.copy()})
            obs = env.step(a)
            joints = env.last_action[:7]  # as sent: clipped to the joint limits
            step += 1
            if step >= max_steps or decided(env):
                break
        rec.chunks[-1]["gripper_after"] = float(obs["gripper"][0])
        if controller:
            n_img = len(stage_images)
            retrying = controller.reopen
            decision = controller.observe(res.reward, gripper=float(obs["gripper"][0]))
            if cfg.reperceive_on_retry and controller.reopen and not retrying:
                kp_new, frames_new = perceive_env(env, cfg.perception)
                _record_perception(rec, step, env, kp_new, frames_new, cfg.perception)
                centres.update(kp_new.centres)
                kp_t = followed_keypoints(kp, centres, device)
            if decision is not None:
                event = {"chunk": chunk_i, "step": step, **controller.trace[-1]}
                if len(stage_images) > n_img:
                    event["image"] = stage_images[-1]
                rec.add_stage_event(event)
        chunk_i += 1

    success = bool(env.success())
    outcome = env.outcome()
    transcript = vlm.transcript.to_dicts() if vlm is not None else []
    for ex in transcript:
        rec.add_vlm(ex)
    collapsed = [s for i, s in enumerate(stages_seen) if i == 0 or s != stages_seen[i - 1]]
    record = {
        "seed": int(seed), "success": success, "steps": int(step), "vlm_queries": len(transcript),
        "stages": collapsed, "outcome": outcome,
        "chunk_ms_median": statistics.median(chunk_ms) if chunk_ms else None, "error": None,
        "steered": steered, "chunks": chunk_i, "instruction": instruction, "notes": notes,
    }
    rec.outcome = {**outcome, "success": success, "steps": int(step), "notes": notes,
                   "controller_trace": controller.trace if controller else []}
    if video is not None:  # the last frame after the final action
        rgb = env.render(camera=vid.camera, width=vid.width, height=vid.height, modalities=("rgb",))["rgb"]
        cam = env.camera(vid.camera, vid.width, vid.height)
        video.add(draw_overlay(rgb, cam.K, cam.T_world_cam, keypoints=_np(kp_t),
                               lines=[f"{cfg.method} | {'success' if success else 'failure'} | {outcome}"],
                               scale=vid.scale))
    env.close()
    return EpisodeResult(record=record, recorder=rec, video=video, annotated=annotated, transcript=transcript)


def save_episode(result: EpisodeResult, folder: str | Path, *, record: bool = True) -> dict[str, Path]:
    """Write an episode's files: recording.h5, video.mp4, keypoints.png, transcript.json, episode.json."""
    from perception.annotate import save_png
    from rewards.vlm import Transcript

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    if record:
        result.recorder.save(folder / "recording.h5")
        paths["recording"] = folder / "recording.h5"
    if result.video is not None:
        p = result.video.save(folder / "video.mp4")
        if p is not None:
            paths["video"] = p
    if result.annotated is not None:
        paths["keypoints"] = save_png(result.annotated, folder / "keypoints.png")
    paths["transcript"] = Transcript.from_dicts(result.transcript).save(folder / "transcript.json")
    programs = result.recorder.programs
    (folder / "episode.json").write_text(json.dumps({**result.record, "programs": programs}, indent=2, default=str))
    paths["episode"] = folder / "episode.json"
    return paths


def run_episodes(cfg: RunConfig, out_dir: str | Path | None, *, progress: bool = True) -> dict[str, Any]:
    """Episodes ``seed .. seed + episodes - 1``; writes summary.json, config.yaml, episodes/NNNN/.

    An episode that raises is recorded with its error and the run goes on.
    """
    from vls.evaluation.episode import error_record

    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        save_config(cfg, out / "config.yaml")
    parts = parts_for(cfg)
    records: list[dict[str, Any]] = []
    seeds = range(cfg.seed, cfg.seed + cfg.episodes)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.episodes, desc=f"{cfg.method} {cfg.task}", unit="ep", dynamic_ncols=True)
    try:
        for i, seed in enumerate(seeds):
            t0 = time.perf_counter()
            try:
                result = run_episode(cfg, seed, parts)
                rec = result.record
                if out is not None:
                    save_episode(result, out / "episodes" / f"{i:04d}", record=cfg.record)
            except Exception as exc:  # noqa: BLE001 - one broken episode must not end the run
                logger.exception("episode with seed %d crashed", seed)
                rec = error_record(seed, f"{type(exc).__name__}: {exc}")
            rec["wall_s"] = time.perf_counter() - t0
            records.append(rec)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(success=f"{sum(r['success'] for r in records)}/{len(records)}")
    finally:
        if bar is not None:
            bar.close()
    summary = {
        "success_rate": sum(r["success"] for r in records) / len(records),
        "n_episodes": len(records),
        "method": cfg.method,
        "episodes": records,
        "config": to_dict(cfg),
    }
    if out is not None:
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    return summary


# ------------------------------------------------------------------------------ eval episodes


def job_config(job) -> RunConfig:
    """The run config of one ``vls eval`` job: defaults <- job overrides <- the job's cell."""
    cfg = build_run_config(None, list(job.overrides))
    data = to_dict(cfg)
    data.update(task=job.task, instruction=job.instruction, perturbation=job.perturbation,
                method=job.method, policy=job.policy, seed=job.seed, episodes=1)
    return from_dict(RunConfig, data)


def job_fingerprint(job) -> str:
    """What a stored ``vls eval`` result depends on beyond its job and the code: the resolved
    run config (preset files and overrides applied; the seed left out) and the policy weights.
    A 16-hex-digit digest."""
    from vls.policies.checkpoint import WEIGHTS_FILE, resolve_checkpoint

    cfg = job_config(job)
    data = to_dict(cfg)
    data.pop("seed")
    digest = hashlib.sha1(json.dumps(data, sort_keys=True, default=str).encode())
    weights = resolve_checkpoint(cfg.checkpoint) / WEIGHTS_FILE
    stat = weights.stat()
    digest.update(_file_digest(str(weights), stat.st_size, stat.st_mtime_ns).encode())
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    """SHA-1 of a file's bytes; ``size`` and ``mtime_ns`` only key the cache."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha1").hexdigest()


def run_episode_job(job, episode_dir: Path | None) -> dict[str, Any]:
    """``vls eval``'s episode function (see ``vls.evaluation.episode``)."""
    cfg = job_config(job)
    if episode_dir is None:
        cfg = dataclasses.replace(cfg, video=dataclasses.replace(cfg.video, enabled=False))
    result = run_episode(cfg, job.seed, parts_for(cfg))
    if episode_dir is not None:
        save_episode(result, episode_dir, record=cfg.record)
    rec = result.record
    return {k: rec[k] for k in SUMMARY_KEYS} | {"steered": rec["steered"], "notes": rec["notes"]}


def format_summary(summary: dict[str, Any]) -> str:
    """A small results table for the end of ``vls run``."""
    rows = ["| episode | seed | success | steps | outcome | VLM queries | chunk ms | note |", "|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(summary["episodes"]):
        ms = r.get("chunk_ms_median")
        note = r.get("error") or "; ".join(r.get("notes") or []) or ""
        rows.append(f"| {i} | {r['seed']} | {'yes' if r['success'] else 'no'} | {r['steps']} | "
                    f"{json.dumps(r['outcome'])} | {r['vlm_queries']} | {'–' if ms is None else f'{ms:.0f}'} | {note[:80]} |")
    n, k = summary["n_episodes"], sum(r["success"] for r in summary["episodes"])
    rows.append(f"\nsuccess {k}/{n} = {100 * summary['success_rate']:.0f}% ({summary['method']})")
    return "\n".join(rows)


__all__ = ["RunConfig", "VideoConfig", "build_run_config", "chunk_seed", "run_episode", "run_episodes",
           "run_episode_job", "save_episode", "targets_for"]

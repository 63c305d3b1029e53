"""``RunConfig``: every option of ``vls run`` and of each ``vls eval`` episode, in one dataclass.

It reaches every config an episode uses: the world (``tabletop``), perception, the VLM and its
sandbox, steering and the controller, the video. ``build_run_config`` resolves it from the
defaults, a steering preset, a YAML file and ``--set a.b=value`` overrides; the resolved config
is written beside every output and recorded in every episode, so a recording re-builds it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.pipeline import PerceptionConfig
from rewards.pool import SandboxConfig
from rewards.vlm.config import VLMConfig
from sim.env import EnvConfig
from vls.config import build_config, load_yaml, to_dict
from vls.controller import ControllerConfig
from vls.methods.config import (
    MethodsConfig,  # the plug-ins' options; importing vls.methods registers their names
)
from vls.steering.config import SteeringConfig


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

    task / perturbation: names a registered world serves (``vls list tasks``).
    instruction: what the VLM is told; "" = the task's default instruction. The world judges
        success against it: its task reads the object(s) it names as the episode's targets
        (``sim.resolve_targets``), once per episode, unless ``targets`` sets them explicitly
        ({"cube": "blue cube", "plate": "green plate"}). No VLM backend decides success.
    method: ``base``, ``vls``, an ablation or a baseline (``vls.steering.methods.METHODS``).
    policy: ``diffusion`` / ``flow`` (the bundled checkpoint ``<kind>_<task>``), a bundled name
        (``diffusion_touch_cube``) or a checkpoint folder.
    preset: a steering preset (``configs/steering/<name>.yaml``) applied under ``steering``
        and ``controller``: ``world`` (the default) = the one the task's world declares
        (``tabletop`` for sim/'s own tasks, ``libero`` for LIBERO's), or a name: ``tabletop``,
        ``libero``, or the paper's Table 2 columns ``calvin``, ``libero_pro``, ``real_world``;
        "" = the dataclass defaults. The resolved name is what the run records.
    episodes, seed: episode i uses seed ``seed + i`` for its scene and its sampler seeds.
    max_steps: control steps per episode (0 = the task's horizon).
    action_steps: actions executed per chunk (0 = the policy's ``n_action_steps``).
    threads: torch CPU threads (results are bit-identical only for the same count).
    kinematics: forward kinematics of a joint-target world's arm in the action adapter:
        "batched" (``vls.policies.adapters.BatchedSerialChain``: a few batched matmuls per joint,
        ~2x faster per call on a CPU) or "pk" (pytorch-kinematics' chain, the same kinematics
        to float rounding; recordings made before this option existed replay with it).
    overlap_steps: overlapped execution, as real-time chunking does. 0 (default) = each chunk is
        computed after the previous one has executed, while the robot waits. d >= 1 = chunk
        k+1 is computed from the observation d control steps before chunk k ends (the
        controller observes then too), with its first d actions fixed to the d actions chunk k
        still executes meanwhile (inpainting: ``steer``'s ``prefix``); it executes from entry
        d on. Needs d + action_steps <= the policy's horizon and the steering sampler (not a
        plug-in method). Either way the summary reports ``wait_share``: the share of control
        steps the robot would have stood still waiting for a chunk at the measured chunk times.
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
    reperceive_on_stage: when the controller moves to a new stage, run perception again on the
        current frame and move the keypoints of every object but the one the gripper holds by
        the shift of its estimated centre (as ``reperceive_on_retry``): a drawer the previous
        stage opened carries its handle's keypoints, and with them the "inside the drawer"
        goal of a later stage, to where the drawer is now. Off (the default; the ``libero``
        preset turns it on) = the keypoints move only on a retried grasp.
    open_on_retry: while the controller retries a grasp (``StageController.reopen``), execute
        the chunk with the gripper commanded open (1), until the gripper is seen open. The
        reopening reward alone (``vls.steering.grasp_hold``, goal "open") did not open it: a
        frozen policy whose fingers have closed stays in its carrying mode. Off = the chunk's
        own gripper commands.
    tabletop, perception, vlm, sandbox, steering, controller, video: the parts' own configs
        (the sandbox costs programs at ``steering.batch_size``, whatever its
        ``deployment_batch`` says).
    methods: options of the plug-in methods (``vls.methods``: gpc, hybrid, fm-steer, resvla).
    """

    task: str = "touch_cube"
    instruction: str = ""
    method: str = "vls"
    policy: str = "diffusion"
    perturbation: str = "none"
    targets: dict[str, str] = field(default_factory=dict)
    preset: str = "world"
    episodes: int = 1
    seed: int = 0
    device: str = "cpu"
    max_steps: int = 0
    action_steps: int = 0
    threads: int = 1
    kinematics: str = "batched"
    overlap_steps: int = 0
    record: bool = True
    max_joint_step: float = 0.1
    reperceive_on_retry: bool = True
    open_on_retry: bool = True
    reperceive_on_stage: bool = False
    video: VideoConfig = field(default_factory=VideoConfig)
    # options of the tabletop world (its task, perturbation and seed come from the run)
    tabletop: EnvConfig = field(default_factory=EnvConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    # a distractor can hide an object from the camera: the episode goes on (unsteered when the
    # instruction's target is the hidden one) instead of crashing on ObjectNotFoundError. The
    # wrist camera sees what the arm hides from the front one when a retried grasp looks again.
    perception: PerceptionConfig = field(
        default_factory=lambda: PerceptionConfig(cameras=["front", "wrist"], on_missing="warn"))
    vlm: VLMConfig = field(default_factory=VLMConfig)
    sandbox: SandboxConfig = field(default_factory=SandboxConfig)
    methods: MethodsConfig = field(default_factory=MethodsConfig)

    def __post_init__(self) -> None:
        from sim import resolve_targets, world_for
        from vls.steering.methods import METHODS

        world = world_for(self.task)  # raises for an unknown task, listing the known ones
        if self.perturbation not in world.perturbations():
            raise ValueError(f"unknown perturbation {self.perturbation!r}; choose from "
                             f"{sorted(world.perturbations())}")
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
        if self.overlap_steps < 0:
            raise ValueError(f"overlap_steps must be >= 0 (0 = off), got {self.overlap_steps}")
        if self.kinematics not in ("batched", "pk"):
            raise ValueError(f"kinematics must be 'batched' or 'pk', got {self.kinematics!r}")
        if self.max_joint_step < 0:
            raise ValueError(f"max_joint_step must be >= 0 (0 = off), got {self.max_joint_step}")
        resolve_targets(self.task, self.instruction, self.targets)  # the world must read them

    @property
    def checkpoint(self) -> str:
        """What ``load_policy`` gets: ``diffusion`` -> ``diffusion_<demo set>``, the bundled
        checkpoint of the task's world (``diffusion_touch_cube``; ``diffusion_libero_spatial``
        for every libero_spatial task); anything else as is."""
        if self.policy not in ("diffusion", "flow"):
            return self.policy
        from sim import world_for

        return f"{self.policy}_{world_for(self.task).trained_on(self.task)}"


def build_run_config(file: str | Path | None = None, overrides: list[str] | None = None,
                     base: dict | None = None) -> RunConfig:
    """Defaults (or ``base``, e.g. a recorded config) <- YAML ``file`` <- ``--set`` overrides.

    A steering ``preset`` named in the file or the overrides fills ``steering``,
    ``controller`` and the top-level options of its ``run`` section first, under the file's and
    the overrides' own values; a preset already
    resolved into ``base`` is not applied again. ``preset: world`` becomes the name the task's
    world declares (``sim.world_for(task).preset``).
    """
    from sim import world_for
    from vls.config import parse_override
    from vls.steering.presets import load_preset, preset_run

    data = to_dict(RunConfig()) if base is None else json.loads(json.dumps(base))
    named = data["preset"] if base is None else None  # the default preset, unless recorded
    task = data["task"]
    if file is not None:
        loaded = load_yaml(file)
        named, task = loaded.get("preset", named), loaded.get("task", task)
    for text in overrides or []:
        path, value = parse_override(text)
        if path == ["preset"]:
            named = value
        elif path == ["task"]:
            task = value
    if named == "world":
        named = world_for(str(task)).preset
        data["preset"] = named
    if named:
        s, c = load_preset(str(named))
        data["steering"], data["controller"] = to_dict(s), to_dict(c)
        run = preset_run(str(named))
        bad = sorted(k for k in run if k not in data or isinstance(data[k], dict))
        if bad:
            raise ValueError(f"preset {named!r}: its run section sets {bad}, which are not "
                             "top-level RunConfig options (nested configs belong in their sections)")
        data.update(run)
    return build_config(RunConfig, file, overrides, base=data)


def chunk_seed(episode_seed: int, chunk_index: int) -> int:
    """Seed of the sampler's generator for chunk ``chunk_index`` of an episode (63-bit)."""
    return int(np.random.SeedSequence([int(episode_seed), int(chunk_index), 7]).generate_state(2, np.uint64)[0] >> 1)

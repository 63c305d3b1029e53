"""Requests to and answers from a VLM backend, as plain dataclasses.

Images are numpy ``(H, W, 3) uint8`` RGB arrays; keypoints are ``(K, 3)`` world-frame positions
in metres, stored as lists of floats so requests hash and serialize the same on every machine.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:  # the sandbox's program type; imported lazily at run time
    from rewards import RewardProgram

Trigger = Literal["reward_high", "reward_low", "gripper", "object_lost"]
TRIGGERS: tuple[str, ...] = ("reward_high", "reward_low", "gripper", "object_lost")
Action = Literal["advance", "maintain", "reinforce"]
ACTIONS: tuple[str, ...] = ("advance", "maintain", "reinforce")


def check_image(image: Any, what: str) -> np.ndarray | None:
    """``None`` or an (H, W, 3) uint8 array (a contiguous copy); anything else is an error."""
    if image is None:
        return None
    arr = np.asarray(image)
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.dtype != np.uint8:
        raise ValueError(f"{what} must be an (H, W, 3) uint8 RGB array, got shape {arr.shape} "
                         f"dtype {arr.dtype}")
    return np.ascontiguousarray(arr)


@dataclass
class RewardRequest:
    """What the model is shown to write the reward program.

    instruction: the task in natural language.
    keypoints: (K, 3) world-frame positions, metres (list, numpy or torch; stored as floats).
    labels: (K,) object name of each keypoint, e.g. "red cube".
    annotated_image: (H, W, 3) uint8 scene image with keypoint indices drawn, or None.
    horizon: T, trajectory length the program is probed with.
    centres: {object name: (3,) world metres} estimated object centres (perception's
        ``Keypoints.centres``: keypoints lie on seen surfaces, a centre inside the object);
        empty when unknown. Every name must label a keypoint.
    extents: {object name: (3,) metres} the size of each object where seen end to end
        (perception's ``Keypoints.extents``); empty when unknown. It is not shown to the model:
        compiling a typed spec reads it (a grasp of an object wider than the hand pinches its
        rim, ``rewards.vlm.spec``).
    robot_base: (3,) world metres, where the robot's base stands (the world's
        ``robot_base.position``); default the origin, the tabletop's (and old recordings').
    robot_yaw: radians about world z, the way the robot faces (its forward; 0 = world +x).
        Directions in an instruction ("the front of the stove", "push it left") are read in
        this frame.
    """

    instruction: str
    keypoints: list[list[float]]
    labels: list[str]
    annotated_image: np.ndarray | None = None
    horizon: int = 16
    centres: dict[str, list[float]] = field(default_factory=dict)
    extents: dict[str, list[float]] = field(default_factory=dict)
    robot_base: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    robot_yaw: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.instruction, str) or not self.instruction.strip():
            raise ValueError("RewardRequest.instruction must be a non-empty string")
        kp = np.asarray(_to_numpy(self.keypoints), dtype=np.float64)
        if kp.ndim != 2 or kp.shape[1] != 3 or kp.shape[0] == 0:
            raise ValueError(f"RewardRequest.keypoints must have shape (K, 3) with K >= 1, got {kp.shape}")
        if not np.isfinite(kp).all():
            raise ValueError("RewardRequest.keypoints holds NaN or inf")
        self.keypoints = kp.tolist()
        self.labels = [str(label) for label in self.labels]
        if len(self.labels) != len(self.keypoints):
            raise ValueError(f"RewardRequest.labels has {len(self.labels)} names for "
                             f"{len(self.keypoints)} keypoints; give one object name per keypoint")
        if int(self.horizon) < 2:
            raise ValueError(f"RewardRequest.horizon must be >= 2, got {self.horizon}")
        self.horizon = int(self.horizon)
        self.annotated_image = check_image(self.annotated_image, "RewardRequest.annotated_image")
        self.centres = self._per_object("centres", self.centres)
        self.extents = self._per_object("extents", self.extents)
        base = np.asarray(_to_numpy(self.robot_base), dtype=np.float64)
        if base.shape != (3,) or not np.isfinite(base).all():
            raise ValueError(f"RewardRequest.robot_base must be 3 finite numbers (world metres), got {base.tolist()}")
        self.robot_base = base.tolist()
        self.robot_yaw = float(self.robot_yaw)
        if not np.isfinite(self.robot_yaw):
            raise ValueError(f"RewardRequest.robot_yaw must be a finite angle in radians, got {self.robot_yaw}")

    def _per_object(self, what: str, values) -> dict[str, list[float]]:
        """``{name: 3 finite floats}`` for objects that label a keypoint; ValueError otherwise."""
        out = {}
        for name, c in dict(values).items():
            c = np.asarray(_to_numpy(c), dtype=np.float64)
            if c.shape != (3,) or not np.isfinite(c).all():
                raise ValueError(f"RewardRequest.{what}[{name!r}] must be 3 finite numbers, got {c.tolist()}")
            if name not in self.labels:
                raise ValueError(f"RewardRequest.{what} names {name!r}, which labels no keypoint; "
                                 f"the objects are {sorted(set(self.labels))}")
            out[str(name)] = c.tolist()
        return out

    @property
    def num_keypoints(self) -> int:
        return len(self.keypoints)

    @property
    def robot_forward(self) -> np.ndarray:
        """The robot's forward, a unit horizontal vector (3,) (world +x at yaw 0)."""
        return np.array([np.cos(self.robot_yaw), np.sin(self.robot_yaw), 0.0]) + 0.0  # + 0.0: no -0.0

    @property
    def robot_left(self) -> np.ndarray:
        """The robot's left, a unit horizontal vector (3,) (world +y at yaw 0, exactly [0, 1, 0])."""
        return np.array([-np.sin(self.robot_yaw), np.cos(self.robot_yaw), 0.0]) + 0.0


@dataclass
class RewardResponse:
    """An accepted reward program and how it was obtained.

    source: the program text that was compiled (after code extraction).
    stages: one description per stage, from the ``# Stage N:`` comments.
    raw: the model's full last reply.
    program: the sandbox's compiled ``RewardProgram``.
    attempts: how many answers it took (1 = accepted at once).
    request_hash: hash of the first request (prompt + image), as in the transcript.
    """

    source: str
    stages: list[str]
    raw: str
    program: RewardProgram
    attempts: int = 1
    request_hash: str = ""

    @property
    def num_stages(self) -> int:
        return self.program.num_stages


@dataclass
class StageRequest:
    """What the model is shown to decide the stage of the next chunk (the Schmitt trigger fired).

    instruction: the task.
    stages: (S,) stage descriptions, stage 1 first.
    current_stage: 1..S, the stage the controller is on now.
    trigger: "reward_high" (normalized reward rose above the upper threshold), "reward_low"
        (fell below the lower one), "gripper" (the gripper changed state) or "object_lost" (the
        closed gripper's fingers, apart around an object, came together: it slipped out).
    normalized_reward: current stage's normalized reward in [0, 1], or None.
    gripper_closed: the gripper state after the trigger (True closed), or None if unknown.
    gripper_opening: the measured finger opening after the trigger in [0, 1] (0 shut .. 1 wide
        open), or None: closed fingers that hold an object stay apart by its width.
    held_opening: the opening at or above which closed fingers hold something on this robot
        (the controller's ``held_opening``), or None if unknown; 0 = the fingers cannot tell
        (a thin rim reads like nothing). Not shown in the prompt: the mock reads it.
    labels: (K,) keypoint object names for the prompt's keypoint list, or None.
    initial_image, current_image: (H, W, 3) uint8 images (the first annotated), or None.
    """

    instruction: str
    stages: list[str]
    current_stage: int
    trigger: Trigger
    normalized_reward: float | None = None
    gripper_closed: bool | None = None
    gripper_opening: float | None = None
    labels: list[str] | None = None
    initial_image: np.ndarray | None = None
    current_image: np.ndarray | None = None
    held_opening: float | None = None

    def __post_init__(self) -> None:
        self.stages = [str(s) for s in self.stages]
        if not self.stages:
            raise ValueError("StageRequest.stages must list at least one stage description")
        if not 1 <= int(self.current_stage) <= len(self.stages):
            raise ValueError(f"StageRequest.current_stage must lie in 1..{len(self.stages)}, "
                             f"got {self.current_stage}")
        self.current_stage = int(self.current_stage)
        if self.trigger not in TRIGGERS:
            raise ValueError(f"StageRequest.trigger {self.trigger!r} is not one of {TRIGGERS}")
        if self.normalized_reward is not None:
            self.normalized_reward = float(self.normalized_reward)
            if not np.isfinite(self.normalized_reward):
                raise ValueError("StageRequest.normalized_reward must be finite or None")
        if self.gripper_opening is not None:
            self.gripper_opening = float(self.gripper_opening)
            if not 0.0 <= self.gripper_opening <= 1.0:
                raise ValueError(f"StageRequest.gripper_opening must lie in [0, 1] or be None, "
                                 f"got {self.gripper_opening}")
        if self.labels is not None:
            self.labels = [str(label) for label in self.labels]
        self.initial_image = check_image(self.initial_image, "StageRequest.initial_image")
        self.current_image = check_image(self.current_image, "StageRequest.current_image")

    @property
    def num_stages(self) -> int:
        return len(self.stages)


@dataclass
class StageDecision:
    """The model's answer to a stage query.

    action: "advance" (a later stage), "maintain" (same stage, as it goes) or "reinforce"
        (same or an earlier stage, steer again because it went wrong).
    stage: 1..S, the stage the next chunk works on.
    guidance_on: whether the next chunk is steered.
    raw: the model's reply.
    done: the model judged every stage complete (it answered stage 0); guidance is off.
    evidence: the model's one-line reason, if given.
    """

    action: Action
    stage: int
    guidance_on: bool
    raw: str = ""
    done: bool = False
    evidence: str = ""

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise ValueError(f"StageDecision.action {self.action!r} is not one of {ACTIONS}")
        if self.stage < 1:
            raise ValueError(f"StageDecision.stage must be >= 1, got {self.stage}")


@dataclass
class Message:
    """One chat message: role ("user" or "assistant"), text, and attached images (H, W, 3) uint8."""

    role: Literal["user", "assistant", "system"]
    text: str
    images: list[np.ndarray] = field(default_factory=list)


def _to_numpy(x: Any) -> Any:
    if hasattr(x, "detach"):  # torch tensor, without importing torch here
        return x.detach().cpu().numpy()
    return x

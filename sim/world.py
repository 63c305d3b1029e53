"""The world seam: what an episode runner needs from a world, and the registry of worlds.

A *world* is one simulated scene with a task in it: the project's tabletop (``sim.env``) or a
benchmark adapter (LIBERO / LIBERO-PRO under ``sim.libero``). The runner, the replay and the
evaluation only use what ``World`` declares, so a new world is a new module and a
``register_world`` call, not a branch in the runner::

    world = make_world("touch_cube", perturbation="position", seed=3, instruction="tap the red block")
    obs = world.observation()                   # what the frozen policy sees (dict of arrays)
    frames = world.render("front", 320, 240)    # {"rgb", "depth", "seg"} for perception
    cam = world.camera("front", 320, 240)       # intrinsics K (3, 3), extrinsics T_world_cam (4, 4)
    obs = world.step(action)                    # one control step, action (D,) of world.action_space
    world.success(), world.outcome(), world.decided()
    world.robot_base                            # RobotBase: where the arm stands, which way it faces

The world owns *what success is*: its task resolves the instruction's targets once per episode
(``resolve_targets``), from its own vocabulary; no VLM backend decides it. The action space is
declared by the world (``ActionSpace``) so the matching action -> end-effector adapter can be
built without knowing which world it is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal, Protocol, runtime_checkable

import numpy as np

ActionKind = Literal["joint_targets", "ee_delta"]


@dataclass(frozen=True)
class ActionSpace:
    """How a world reads one action vector ``(dim,)``.

    kind: ``"joint_targets"`` (arm joint-position targets [rad], then the gripper command; the EE
        trajectory of a chunk is forward kinematics of ``urdf_path`` to ``ee_link``) or
        ``"ee_delta"`` (end-effector displacement per step in the first three entries, then
        rotation and the gripper; the EE trajectory is the current EE position plus the cumulative
        sum of ``delta_scale`` · the position entries).
    dim: entries per action. num_joints: arm joints (``joint_targets``); 0 otherwise.
    gripper_index: entry of the gripper command. gripper_open / gripper_closed: the commands that
        open / close it (the tabletop: 1 / 0; robosuite: -1 / 1).
    delta_scale: metres of EE motion per unit of the position entries (``ee_delta``; measured by
        the world's own calibration, not guessed).
    urdf_path, ee_link: the kinematic chain of ``joint_targets`` worlds.
    """

    kind: ActionKind
    dim: int
    gripper_index: int = -1
    gripper_open: float = 1.0
    gripper_closed: float = 0.0
    num_joints: int = 0
    delta_scale: float = 1.0
    urdf_path: Path | None = None
    ee_link: str = "ee"

    def __post_init__(self) -> None:
        if self.kind not in ("joint_targets", "ee_delta"):
            raise ValueError(f"action space kind must be 'joint_targets' or 'ee_delta', got {self.kind!r}")
        if self.dim < 1 or not -self.dim <= self.gripper_index < self.dim:
            raise ValueError(f"action space needs dim >= 1 and a gripper index inside it, got "
                             f"dim={self.dim}, gripper_index={self.gripper_index}")
        if self.kind == "joint_targets" and not 0 < self.num_joints < self.dim:
            raise ValueError(f"a joint_targets action space needs 0 < num_joints < dim, got {self.num_joints}")
        if self.kind == "ee_delta" and (self.dim < 3 or self.delta_scale <= 0):
            raise ValueError("an ee_delta action space needs dim >= 3 and delta_scale > 0")

    def open_gripper(self, action: np.ndarray) -> np.ndarray:
        """``action (dim,)`` with the gripper commanded open."""
        out = np.array(action, dtype=np.float64, copy=True)
        out[self.gripper_index] = self.gripper_open
        return out

    def limit_joint_step(self, action: np.ndarray, previous: np.ndarray, max_step: float) -> np.ndarray:
        """``action (dim,)`` with each joint target moved at most ``max_step`` [rad] from
        ``previous (num_joints,)``; the other entries kept. Unchanged when ``max_step`` is 0 or
        the actions are not joint targets."""
        if max_step <= 0 or self.kind != "joint_targets":
            return action
        n = self.num_joints
        out = np.array(action, dtype=np.float64, copy=True)
        out[:n] = previous + np.clip(out[:n] - previous, -max_step, max_step)
        return out


@dataclass(frozen=True)
class RobotBase:
    """Where the robot stands in a world: ``position (3,)`` of its base body, world metres, and
    ``yaw`` [rad], the heading of the base's x axis (its forward) about world z (0 = world +x).

    Worlds differ: the tabletop's base is the world origin facing +x; LIBERO's stands at about
    x = -0.66 m. Directions a person gives ("the front of the stove", "push it left") are in this
    frame, so a world measures it from its model (``of_body``) and the runner hands it on.
    """

    position: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        p = tuple(float(v) for v in np.asarray(self.position, dtype=np.float64).reshape(-1))
        if len(p) != 3 or not np.isfinite(p).all() or not np.isfinite(self.yaw):
            raise ValueError(f"a robot base needs a finite (3,) position and yaw, got {self.position}, {self.yaw}")
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "yaw", float(self.yaw))

    @classmethod
    def of_body(cls, model, data, body: str) -> RobotBase:
        """The pose of MuJoCo body ``body`` in ``data`` (after a forward pass): its origin and
        the heading of its x axis projected on the floor."""
        b = model.body(body).id
        x_axis = data.xmat[b].reshape(3, 3)[:, 0]
        return cls(tuple(data.xpos[b]), float(np.arctan2(x_axis[1], x_axis[0])))


ROBOT_AT_ORIGIN = RobotBase((0.0, 0.0, 0.0))  # the tabletop's; what a request or recording without one means


@runtime_checkable
class World(Protocol):
    """One scene with a task, as the runner drives it (see the module docstring).

    task: ``sim.tasks.Task`` (name, instruction, targets role -> object name, horizon).
    objects: {object name: body name}, the objects perception may ground, slot order.
    geom_to_object: {geom id: object name} for reading segmentation renders.
    cameras: camera names ``render`` and ``camera`` accept.
    action_space: see ``ActionSpace``.
    workspace_bounds: ``[[x_lo, x_hi], [y_lo, y_hi], [z_lo, z_hi]]`` world metres, the box
        perception keeps keypoints in (the table in front of the robot).
    control_dt: seconds one ``step`` lasts on the robot (what a chunk's compute time is
        measured against).
    robot_base: ``RobotBase``, the arm's base pose measured from the model.
    """

    task: object
    action_space: ActionSpace
    workspace_bounds: list[list[float]]

    @property
    def control_dt(self) -> float: ...
    @property
    def objects(self) -> dict[str, str]: ...
    @property
    def geom_to_object(self) -> dict[int, str]: ...
    @property
    def cameras(self) -> tuple[str, ...]: ...
    @property
    def robot_base(self) -> RobotBase: ...
    def observation(self) -> dict[str, np.ndarray]: ...
    def step(self, action: np.ndarray) -> dict[str, np.ndarray]: ...
    def camera(self, name: str, width: int, height: int): ...
    def render(self, camera: str, width: int, height: int,
               modalities: tuple[str, ...] = ("rgb", "depth", "seg")) -> dict[str, np.ndarray]: ...
    def success(self) -> bool: ...
    def outcome(self) -> dict: ...
    def decided(self) -> bool: ...
    def gripper_opening(self, obs: dict[str, np.ndarray]) -> float: ...
    def last_sent(self) -> np.ndarray: ...
    def physics_state(self) -> dict[str, np.ndarray]: ...
    def close(self) -> None: ...


WorldFactory = Callable[..., World]


TargetResolver = Callable[[str, str, "dict[str, str] | None"], "dict[str, str] | None"]


@dataclass(frozen=True)
class WorldEntry:
    """A registered world: its name, a factory, the task and perturbation names it serves, and
    how its tasks read an instruction's targets without building a scene, and the steering
    preset (``configs/steering/<preset>.yaml``) a run in it uses unless told otherwise."""

    name: str
    factory: WorldFactory
    tasks: Callable[[], list[str]]
    perturbations: Callable[[], list[str]]
    targets: TargetResolver
    action_space: Callable[[str], ActionSpace]
    preset: str = ""
    trained_on: Callable[[str], str] = str


WORLDS: dict[str, WorldEntry] = {}


def register_world(name: str, factory: WorldFactory, *, tasks: Callable[[], list[str]],
                   perturbations: Callable[[], list[str]], targets: TargetResolver,
                   action_space: Callable[[str], ActionSpace], preset: str = "",
                   trained_on: Callable[[str], str] = str) -> None:
    """Add a world. ``factory(task, perturbation, seed, *, instruction, targets, **options)``
    returns a reset ``World``; ``tasks()`` / ``perturbations()`` list the names it accepts
    (called lazily, so a world whose package is not installed costs nothing until asked);
    ``targets(task, instruction, explicit)`` returns the roles -> objects the episode will be
    judged against (None: the task's defaults), raising ValueError for an instruction the task
    cannot read; ``action_space(task)`` the actions its worlds take (known without a scene, so an
    offline replay builds the same action adapter); ``preset`` the steering preset tuned for it
    ("" = the steering dataclass defaults); ``trained_on(task)`` the name of the demo set a
    bundled policy for ``task`` learned from (``<kind>_<name>`` is its checkpoint; default: the
    task itself)."""
    if name in WORLDS:
        raise ValueError(f"world {name!r} is registered twice")
    WORLDS[name] = WorldEntry(name, factory, tasks, perturbations, targets, action_space, preset,
                              trained_on)


def world_for(task: str) -> WorldEntry:
    """The registered world that serves ``task``; ValueError listing every task otherwise."""
    known: list[str] = []
    for entry in WORLDS.values():
        try:
            names = entry.tasks()
        except ImportError:
            continue
        if task in names:
            return entry
        known.extend(names)
    raise ValueError(f"unknown task {task!r}; choose from {sorted(known)}")


def resolve_targets(task: str, instruction: str = "", explicit: dict[str, str] | None = None
                    ) -> dict[str, str] | None:
    """What ``task``'s world will judge an episode against: ``explicit`` targets, else the ones
    its task reads from ``instruction``, else None (the task's defaults)."""
    return world_for(task).targets(task, instruction, explicit)


def make_world(task: str, perturbation: str = "none", seed: int = 0, *, instruction: str = "",
               targets: dict[str, str] | None = None, **options) -> World:
    """Build and reset the world that serves ``task`` (``options`` go to its factory)."""
    entry = world_for(task)
    if perturbation not in entry.perturbations():
        raise ValueError(f"unknown perturbation {perturbation!r} for the {entry.name} world; "
                         f"choose from {sorted(entry.perturbations())}")
    return entry.factory(task, perturbation, seed, instruction=instruction, targets=targets, **options)

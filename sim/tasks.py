"""Task registry: which objects a task puts on the table, its instruction, success and outcome.

Tasks register by name with ``@register_task("touch_cube")``; ``TASKS`` maps names to classes.
A task has *roles* (``"cube"``, ``"plate"``) each filled by one target object chosen from the
task's candidates, so an episode can be asked for "the blue cube" while play data picks targets
at random. Success and outcome are judged from simulator state by the env's contact tracking:

- ``touch_cube``: success when the first cube the gripper (hand or finger geoms) touches is the
  target; outcome ``{"touched": first cube touched or None}``.
- ``place_cube``: success when the target cube rests on the target plate, released (no gripper
  contact) and nearly still; outcome ``{"grasped": first cube lifted in the gripper or None,
  "placed_on": plate the grasped cube now rests on, released, or None}``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from sim.objects import PLATE_RADIUS, ObjectSpec, cube, plate

if TYPE_CHECKING:
    from sim.env import TabletopEnv

TASKS: dict[str, type[TaskDef]] = {}


def register_task(name: str):
    """Class decorator: ``@register_task("touch_cube")`` adds the class to ``TASKS``."""

    def deco(cls):
        if name in TASKS:
            raise ValueError(f"task {name!r} is registered twice")
        cls.name = name
        TASKS[name] = cls
        return cls

    return deco


def get_task(name: str) -> TaskDef:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; choose from {sorted(TASKS)}")
    return TASKS[name]()


@dataclass(frozen=True)
class Task:
    """What an episode asks for: task name, instruction, targets (role -> object name)."""

    name: str
    instruction: str
    targets: dict[str, str] = field(default_factory=dict)
    horizon: int = 100

    @property
    def target(self) -> str:
        """The main target object (the cube)."""
        return next(iter(self.targets.values()))

    @property
    def target_names(self) -> tuple[str, ...]:
        return tuple(self.targets.values())


class TaskDef:
    """Base class of a registered task. Subclasses set ROLES, DEFAULT_TARGETS, TEMPLATE."""

    name: ClassVar[str] = ""
    ROLES: ClassVar[dict[str, tuple[str, ...]]] = {}
    DEFAULT_TARGETS: ClassVar[dict[str, str]] = {}
    TEMPLATE: ClassVar[str] = ""
    HORIZON: ClassVar[int] = 100     # control steps an episode may take by default

    def objects(self) -> list[ObjectSpec]:
        """Nominal objects in observation-slot order."""
        raise NotImplementedError

    def resolve_targets(self, targets: dict[str, str] | str | None,
                        rng: np.random.Generator | None = None) -> dict[str, str]:
        """None -> defaults; "random" -> uniform per role (needs rng); "blue cube" -> main role;
        dict -> checked against the candidates (missing roles take defaults)."""
        if targets is None:
            return dict(self.DEFAULT_TARGETS)
        if isinstance(targets, str):
            if targets == "random":
                if rng is None:
                    raise ValueError("targets='random' needs an rng")
                return {role: str(rng.choice(c)) for role, c in self.ROLES.items()}
            targets = {next(iter(self.ROLES)): targets}
        out = dict(self.DEFAULT_TARGETS)
        for role, name in targets.items():
            if role not in self.ROLES:
                raise ValueError(f"task {self.name!r} has no role {role!r}; roles: {sorted(self.ROLES)}")
            if name not in self.ROLES[role]:
                raise ValueError(
                    f"task {self.name!r}: {name!r} cannot be the {role}; choose from {list(self.ROLES[role])}"
                )
            out[role] = name
        return out

    def make_task(self, targets: dict[str, str]) -> Task:
        return Task(self.name, self.TEMPLATE.format(**targets), dict(targets), self.HORIZON)

    def success(self, env: TabletopEnv) -> bool:
        raise NotImplementedError

    def outcome(self, env: TabletopEnv) -> dict:
        raise NotImplementedError


CUBE_COLORS = ("red", "green", "blue")
PLATE_COLORS = ("green", "blue")


@register_task("touch_cube")
class TouchCube(TaskDef):
    ROLES = {"cube": tuple(f"{c} cube" for c in CUBE_COLORS)}
    DEFAULT_TARGETS = {"cube": "red cube"}
    TEMPLATE = "touch the {cube}"
    HORIZON = 80

    def objects(self) -> list[ObjectSpec]:
        return [cube(c) for c in CUBE_COLORS]

    def success(self, env: TabletopEnv) -> bool:
        return env.first_touched == env.task.targets["cube"]

    def outcome(self, env: TabletopEnv) -> dict:
        return {"touched": env.first_touched}


@register_task("place_cube")
class PlaceCube(TaskDef):
    ROLES = {"cube": tuple(f"{c} cube" for c in CUBE_COLORS),
             "plate": tuple(f"{c} plate" for c in PLATE_COLORS)}
    DEFAULT_TARGETS = {"cube": "red cube", "plate": "green plate"}
    TEMPLATE = "put the {cube} on the {plate}"
    HORIZON = 200
    MAX_SPEED = 0.05        # [m/s] a cube moving faster is not resting

    def objects(self) -> list[ObjectSpec]:
        return [cube(c) for c in CUBE_COLORS] + [plate(c) for c in PLATE_COLORS]

    def resting_on(self, env: TabletopEnv, cube_name: str) -> str | None:
        """The plate ``cube_name`` rests on, released and nearly still, or None."""
        if env.gripper_contacts(cube_name):
            return None
        if np.linalg.norm(env.object_velocity(cube_name)) > self.MAX_SPEED:
            return None
        pos = env.object_position(cube_name)
        for name in env.objects_of_kind("plate"):
            plate_pos = env.object_position(name)
            if (np.hypot(*(pos[:2] - plate_pos[:2])) < PLATE_RADIUS
                    and env.in_contact(cube_name, name)):
                return name
        return None

    def success(self, env: TabletopEnv) -> bool:
        return self.resting_on(env, env.task.targets["cube"]) == env.task.targets["plate"]

    def outcome(self, env: TabletopEnv) -> dict:
        grasped = env.first_grasped
        return {"grasped": grasped,
                "placed_on": self.resting_on(env, grasped) if grasped else None}

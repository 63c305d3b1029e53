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

The task also says what an instruction asks for (``targets_from_instruction``: "press the
crimson block" -> ``{"cube": "red cube"}``, from the world's own vocabulary of colours and
shapes) and when an episode is decided: success, or a complete behavior on some object
(``behavior_complete``: a cube touched; a grasped cube released on a plate), which is what play
data teaches whatever the instruction.
"""

from __future__ import annotations

import re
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


# the world's words for its colours and shapes (an instruction may use any of them)
COLOR_WORDS = {"red": "red", "crimson": "red", "scarlet": "red", "ruby": "red", "cherry": "red",
               "green": "green", "emerald": "green", "lime": "green", "olive": "green",
               "blue": "blue", "navy": "blue", "azure": "blue", "cobalt": "blue", "sapphire": "blue"}
SHAPE_WORDS = {"cube": "cube", "cubes": "cube", "block": "cube", "blocks": "cube", "box": "cube",
               "brick": "cube", "cuboid": "cube", "plate": "plate", "plates": "plate",
               "dish": "plate", "saucer": "plate", "platter": "plate"}
COLOR_REACH = 3  # a colour word names the shape at most this many words after it


def mentioned_objects(instruction: str) -> list[str]:
    """Object names ("red cube") an instruction mentions, in order: each shape word with the
    colour word shortly before it ("put the crimson block on the blue dish" -> ["red cube",
    "blue plate"]). A shape without a colour is left out."""
    words = re.findall(r"[a-z]+", instruction.lower())
    found, color, color_at = [], None, -COLOR_REACH - 1
    for i, w in enumerate(words):
        if w in COLOR_WORDS:
            color, color_at = COLOR_WORDS[w], i
        elif w in SHAPE_WORDS and color is not None and i - color_at <= COLOR_REACH:
            found.append(f"{color} {SHAPE_WORDS[w]}")
            color = None
    return found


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

    def targets_from_instruction(self, instruction: str) -> dict[str, str]:
        """Roles -> objects an instruction names: each role takes the first mentioned object it
        can hold (``mentioned_objects``); roles it does not name take the defaults. Raises
        ValueError when it names no object this task can target."""
        out: dict[str, str] = {}
        for name in mentioned_objects(instruction):
            role = next((r for r, names in self.ROLES.items() if name in names and r not in out), None)
            if role is not None:
                out[role] = name
        if not out:
            raise ValueError(
                f"instruction {instruction!r} names no object task {self.name!r} can target; "
                f"candidates: {dict(self.ROLES)} (or set them, e.g. --set targets.cube='red cube')")
        return self.resolve_targets(out)

    def behavior_complete(self, outcome: dict) -> bool:
        """Whether ``outcome`` shows a complete behavior on some object (whichever)."""
        raise NotImplementedError

    def chosen_target(self, outcome: dict) -> str | None:
        """Which object(s) the behavior went for ("red cube", "red cube -> green plate")."""
        raise NotImplementedError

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

    def behavior_complete(self, outcome: dict) -> bool:
        return outcome.get("touched") is not None

    def chosen_target(self, outcome: dict) -> str | None:
        return outcome.get("touched")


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

    def behavior_complete(self, outcome: dict) -> bool:
        return outcome.get("grasped") is not None and outcome.get("placed_on") is not None

    def chosen_target(self, outcome: dict) -> str | None:
        g, p = outcome.get("grasped"), outcome.get("placed_on")
        return f"{g} -> {p}" if g and p else (f"{g} -> (none)" if g else None)

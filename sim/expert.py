"""Scripted expert: a phase state machine over TCP waypoints, tracked by the differential-IK QP.

The expert reads privileged simulator state (object poses, contacts) and emits the env's
actions at the control rate: 7 joint-position targets (a commanded configuration integrated by
:class:`sim.ik.DiffIK`) + a gripper command (1 open, 0 closed). The TCP is kept pointing
straight down; its yaw is chosen per episode from the target cube's faces, taking the finger
orientation with the most room to the neighbouring objects.

Phases (each a TCP goal, a gripper command, a tolerance and a speed cap):

- ``touch_cube``: ``approach`` above the target cube with the gripper closing, ``descend``
  until the fingers touch it, ``hold`` there briefly, ``retreat`` a few centimetres up.
- ``place_cube``: ``approach`` above the cube with the fingers open, ``descend`` around it,
  ``grasp`` (close and wait), ``lift`` to a carry height that clears every object on the way,
  ``carry`` above the target plate, ``lower`` until the cube touches the plate,
  ``release`` (open and wait), ``retreat`` up.

A phase ends when the measured TCP is within its tolerance (and, for gripper phases, after a
fixed wait); a phase that overruns its step budget ends the episode as a failure.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from sim import robot
from sim.ik import DiffIK, IKConfig, top_down_rotation
from sim.objects import shape_mesh

if TYPE_CHECKING:
    from sim.env import TabletopEnv

logger = logging.getLogger(__name__)

# Gripper geometry from panda.xml, in the TCP frame: finger pads reach from the TCP up 0.042 m;
# a pad is 0.017 m thick outside the opening; the palm is 0.2 m long (along the opening axis),
# 0.05 m wide and starts 0.045 m above the TCP.
PAD_LENGTH = 0.042
PAD_THICKNESS = 0.017
PALM_HALF_LENGTH = 0.10
PALM_HALF_WIDTH = 0.025
PALM_BOTTOM = 0.045


@dataclass
class ExpertConfig:
    """Heights [m], speeds [m/s], gripper commands and step budgets of the scripted expert.

    approach_height: TCP above the target's top before descending.
    touch_depth: how far below the cube's top the touch descent aims (contact stops it first).
    touch_hold: control steps to stay on the cube after the touch.
    touch_retreat: rise after the touch.
    grasp_height: TCP above the table when closing on a cube (pads cover 1..4 cm of it).
    grasp_open: gripper command while approaching a grasp (0.75 -> 6 cm finger gap).
    carry_height: minimum TCP height while carrying; raised to clear taller objects on the way.
    clearance: free height kept between a carried cube (or the fingers) and other objects.
    place_depth: how far below the plate top the cube's lowest corner aims when lowering
        (contact between cube and plate stops the descent first, so the cube is set down, not
        dropped).
    retreat_height: rise after releasing.
    min_room: gap [m] between gripper and neighbours that counts as enough when picking the yaw.
    grasp_yaw: how the TCP yaw over a cube is picked. "roomy": of the two face-aligned yaws the
        one with room around the gripper (and, for a grasp, the finger axis along the carry
        direction); "nearest": always the face-aligned yaw with the smallest wrist turn. The
        roomy choice flips the wrist by 90 degrees with the neighbours and the chosen plate,
        which an instruction-free policy cannot tell apart and so averages into a diagonal
        grasp that misses; "nearest" gives play data one wrist mode.
    tolerance / fine_tolerance: reach tolerance of transit / precise phases (measured TCP).
    fast_speed / slow_speed: speed caps of transit / contact phases.
    gripper_steps: control steps to wait for the fingers to close or open.
    phase_steps: step budget of one phase before the episode counts as failed.
    """

    ik: IKConfig = field(default_factory=IKConfig)
    approach_height: float = 0.08
    touch_depth: float = 0.01
    touch_retreat: float = 0.08
    touch_hold: int = 2
    grasp_height: float = 0.012
    grasp_open: float = 0.75
    carry_height: float = 0.14
    clearance: float = 0.04
    place_depth: float = 0.008
    min_room: float = 0.03
    grasp_yaw: Literal["roomy", "nearest"] = "roomy"
    retreat_height: float = 0.10
    tolerance: float = 0.012
    fine_tolerance: float = 0.004
    fast_speed: float = 0.18
    slow_speed: float = 0.09
    gripper_steps: int = 4
    phase_steps: int = 50

    def __post_init__(self) -> None:
        for name in ("approach_height", "touch_retreat", "grasp_height", "carry_height",
                     "retreat_height", "tolerance", "fine_tolerance", "fast_speed", "slow_speed"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ExpertConfig.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("touch_depth", "clearance", "place_depth", "min_room"):
            if getattr(self, name) < 0:
                raise ValueError(f"ExpertConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.grasp_yaw not in ("roomy", "nearest"):
            raise ValueError(f"ExpertConfig.grasp_yaw must be 'roomy' or 'nearest', got {self.grasp_yaw!r}")
        if not 0.0 <= self.grasp_open <= 1.0:
            raise ValueError(f"ExpertConfig.grasp_open must be in [0, 1], got {self.grasp_open}")
        if self.gripper_steps < 1 or self.phase_steps < 1 or self.touch_hold < 0:
            raise ValueError("ExpertConfig.gripper_steps and phase_steps must be >= 1, "
                             "touch_hold >= 0")


@dataclass
class Phase:
    """One waypoint of the script.

    goal: called once when the phase starts -> TCP goal (3,) in the world [m].
    gripper: command held during the phase. wait: steps to hold after reaching the goal.
    until: optional predicate that ends the phase early (e.g. "a finger touched the cube").
    """

    name: str
    goal: Callable[[], np.ndarray]
    gripper: float
    tolerance: float
    speed: float
    wait: int = 0
    until: Callable[[], bool] | None = None


def _yaw_of(rot: np.ndarray) -> float:
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def _wrap_half_pi(yaw: float) -> float:
    """Yaw modulo pi/2 into [-pi/4, pi/4): a cube looks the same every quarter turn."""
    return float((yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from point p (2,) to the segment a-b (2,)."""
    ab = b - a
    t = 0.0 if not np.any(ab) else float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


class ScriptedExpert:
    """Drives a :class:`sim.env.TabletopEnv` through its task; ``reset()`` then ``act()`` per step.

    The targets are the env's current ``env.task.targets`` (pick them with
    ``env.reset(seed, targets="random")`` for play data).
    """

    def __init__(self, env: TabletopEnv, cfg: ExpertConfig | None = None) -> None:
        self.env = env
        self.cfg = cfg or ExpertConfig()
        self.ik: DiffIK | None = None
        self.phases: list[Phase] = []

    # ------------------------------------------------------------------ planning
    def reset(self) -> None:
        """Plan the episode for the env's current scene and targets (call after env.reset)."""
        env = self.env
        if self.ik is None or self.ik.model is not env.model:
            self.ik = DiffIK(env.model, robot.JOINT_NAMES, site=robot.EE_LINK, cfg=self.cfg.ik,
                             joint_limits=robot.JOINT_LIMITS, q_rest=robot.HOME_QPOS)
        self.q_cmd = env.arm_qpos()
        self.gripper = float(env.last_action[7])
        self.failed: str | None = None
        self.index = 0
        self._phase_steps = 0
        self._waited = 0
        self._goal: np.ndarray | None = None
        task = env.task.name
        if task == "touch_cube":
            self.phases = self._plan_touch(env.task.targets["cube"])
        elif task == "place_cube":
            self.phases = self._plan_place(env.task.targets["cube"], env.task.targets["plate"])
        else:
            raise ValueError(f"the scripted expert knows touch_cube and place_cube, not {task!r}")
        logger.debug("expert plan for %s: %s (yaw %.2f)", env.task.targets,
                     [p.name for p in self.phases], self.yaw)

    def _spec(self, name: str):
        return next(o for o in self.env.object_specs if o.name == name)

    def _top(self, name: str) -> float:
        """Current height [m] of the top of object ``name``."""
        return float(self.env.object_position(name)[2] + shape_mesh(self._spec(name).shape).bounds[1, 2])

    def _others(self, *exclude: str) -> list[tuple[np.ndarray, float, float]]:
        """(xy (2,), footprint radius, top height) of every object not in ``exclude``."""
        out = []
        for o in self.env.object_specs:
            if o.name in exclude:
                continue
            out.append((self.env.object_position(o.name)[:2], o.footprint_radius, self._top(o.name)))
        return out

    def _choose_yaw(self, name: str, opening: float, tcp_height: float,
                    carry_dir: np.ndarray | None = None) -> float:
        """TCP yaw aligned with cube ``name``'s faces, with the most room around the gripper.

        opening: finger gap / 2 [m] used near the cube; tcp_height: lowest TCP height [m];
        carry_dir: optional xy direction (2,) the cube will be carried in.
        Of the two face-aligned finger axes, take one whose pads (and palm, for objects taller
        than the palm's lowest point) keep ``min_room`` from the other objects (else the one with
        the most room); among those prefer the finger axis along ``carry_dir`` (a held cube
        can swing about the finger axis, so accelerating across it tilts the cube), then the
        smaller wrist turn. With ``grasp_yaw="nearest"`` the smaller wrist turn alone decides.
        """
        base = _wrap_half_pi(_yaw_of(self.env.object_rotation(name)))
        if self.cfg.grasp_yaw == "nearest":
            return base
        center = self.env.object_position(name)[:2]
        others = self._others(name)
        best, best_room = base, -np.inf
        for yaw in (base, base + np.pi / 2 if base < 0 else base - np.pi / 2):
            axis = np.array([np.sin(yaw), -np.cos(yaw)])  # TCP y axis = finger opening axis
            room = np.inf
            for xy, radius, top in others:
                pads = _segment_distance(xy, center - axis * (opening + PAD_THICKNESS),
                                         center + axis * (opening + PAD_THICKNESS))
                room = min(room, pads - radius - 0.01)
                if top > tcp_height + PALM_BOTTOM - self.cfg.clearance / 2:
                    palm = _segment_distance(xy, center - axis * PALM_HALF_LENGTH,
                                             center + axis * PALM_HALF_LENGTH)
                    room = min(room, palm - radius - PALM_HALF_WIDTH)
            score = min(room, self.cfg.min_room) - 1e-3 * abs(yaw)
            if carry_dir is not None and np.linalg.norm(carry_dir) > 1e-6:
                d = carry_dir / np.linalg.norm(carry_dir)
                across = abs(axis[0] * d[1] - axis[1] * d[0])  # |sin| of the angle between them
                score -= 1e-2 * across
            if score > best_room:
                best, best_room = yaw, score
        return float(best)

    def _transit_height(self, a: np.ndarray, b: np.ndarray, reach: float, *exclude: str) -> float:
        """Lowest safe height [m] for something of radius ``reach`` moving from xy a to xy b."""
        top = 0.0
        for xy, radius, h in self._others(*exclude):
            if _segment_distance(xy, a, b) < radius + reach + 0.02:
                top = max(top, h)
        return top + self.cfg.clearance

    def _plan_touch(self, cube: str) -> list[Phase]:
        cfg = self.cfg
        pos = self.env.object_position(cube)
        top = self._top(cube)
        self.yaw = self._choose_yaw(cube, 0.0, top)
        start = self.env.ee_position()[:2]
        hover = max(top + cfg.approach_height,
                    self._transit_height(start, pos[:2], PALM_HALF_LENGTH, cube) + PALM_BOTTOM)

        def touched() -> bool:
            return self.env.first_touched is not None

        return [
            Phase("approach", lambda: np.array([pos[0], pos[1], hover]), 0.0, cfg.tolerance,
                  cfg.fast_speed),
            Phase("descend", lambda: np.array([pos[0], pos[1], top - cfg.touch_depth]), 0.0,
                  cfg.fine_tolerance, cfg.slow_speed, until=touched),
            Phase("hold", lambda: self.env.ee_position(), 0.0, cfg.tolerance, cfg.slow_speed,
                  wait=cfg.touch_hold),
            Phase("retreat", lambda: self.env.ee_position() + [0, 0, cfg.touch_retreat], 0.0,
                  cfg.tolerance, cfg.slow_speed),
        ]

    def _plan_place(self, cube: str, plate: str) -> list[Phase]:
        cfg = self.cfg
        env = self.env
        pos = env.object_position(cube)
        top = self._top(cube)
        half_gap = cfg.grasp_open * robot.FINGER_MAX_OPENING
        plate_xy = env.object_position(plate)[:2]
        self.yaw = self._choose_yaw(cube, half_gap, cfg.grasp_height, plate_xy - pos[:2])
        start = env.ee_position()[:2]
        hover = max(top + cfg.approach_height,
                    self._transit_height(start, pos[:2], PALM_HALF_LENGTH, cube) + PALM_BOTTOM)
        plate_top = self._top(plate)
        half = top - pos[2]  # cube half height
        # a carried cube's bottom hangs grasp_height below the TCP and is its lowest point
        carry = max(cfg.carry_height,
                    self._transit_height(pos[:2], plate_xy, PALM_HALF_LENGTH, cube, plate)
                    + cfg.grasp_height)
        grasp_z = pos[2] - half + cfg.grasp_height

        def lower_goal() -> np.ndarray:
            # where (and how tilted) the cube sits in the hand decides the TCP goal: the cube's
            # centre goes over the plate's centre and its lowest corner just below the plate top
            tcp = env.ee_position()
            center = env.object_position(cube)
            corners = shape_mesh("box").vertices @ env.object_rotation(cube).T + center
            drop = corners[:, 2].min() - (plate_top - cfg.place_depth)
            xy = plate_xy + (tcp[:2] - center[:2])
            return np.array([xy[0], xy[1], tcp[2] - drop])

        return [
            Phase("approach", lambda: np.array([pos[0], pos[1], hover]), cfg.grasp_open,
                  cfg.tolerance, cfg.fast_speed),
            Phase("descend", lambda: np.array([pos[0], pos[1], grasp_z]), cfg.grasp_open,
                  cfg.fine_tolerance, cfg.slow_speed),
            Phase("grasp", lambda: np.array([pos[0], pos[1], grasp_z]), 0.0, cfg.fine_tolerance,
                  cfg.slow_speed, wait=cfg.gripper_steps),
            Phase("lift", lambda: np.array([pos[0], pos[1], carry]), 0.0, cfg.tolerance,
                  cfg.slow_speed),
            Phase("carry", lambda: np.array([plate_xy[0], plate_xy[1], carry]), 0.0,
                  cfg.tolerance, cfg.fast_speed),
            Phase("lower", lower_goal, 0.0, 0.5 * cfg.fine_tolerance, cfg.slow_speed,
                  until=lambda: env.in_contact(cube, plate)),
            Phase("release", lambda: env.ee_position(), 1.0, cfg.tolerance, cfg.slow_speed,
                  wait=cfg.gripper_steps),
            Phase("retreat", lambda: env.ee_position() + [0, 0, cfg.retreat_height], 1.0,
                  cfg.tolerance, cfg.fast_speed),
        ]

    # ------------------------------------------------------------------ acting
    @property
    def done(self) -> bool:
        return self.failed is not None or self.index >= len(self.phases)

    @property
    def phase(self) -> str:
        if self.failed is not None:
            return "failed"
        return self.phases[self.index].name if self.index < len(self.phases) else "done"

    @property
    def in_transit(self) -> bool:
        """True in a free-space phase (coarse tolerance, no contact or gripper wait), where small
        execution errors are harmless and the plan simply recovers from them."""
        if self.done:
            return False
        phase = self.phases[self.index]
        return phase.tolerance >= self.cfg.tolerance and phase.wait == 0 and phase.until is None

    def act(self) -> np.ndarray:
        """Next action (8,): 7 joint targets [rad] + gripper command; holds still once done."""
        if self.done:
            return np.concatenate([self.q_cmd, [self.gripper]])
        phase = self.phases[self.index]
        if self._goal is None:
            self._goal = np.asarray(phase.goal(), dtype=float)
        self.q_cmd = self.ik.step(self.q_cmd, self._goal, top_down_rotation(self.yaw),
                                  max_speed=phase.speed)
        self.gripper = phase.gripper
        action = np.concatenate([self.q_cmd, [self.gripper]])
        self._phase_steps += 1
        return action

    def observe(self) -> None:
        """Advance the phase from the state after the last action (call after env.step)."""
        if self.done or self._goal is None:
            return
        phase = self.phases[self.index]
        reached = np.linalg.norm(self.env.ee_position() - self._goal) < phase.tolerance
        if phase.until is not None and phase.until():
            reached, self._waited = True, phase.wait
        if reached:
            self._waited += 1
            if self._waited > phase.wait:
                self._next()
                return
        if self._phase_steps >= self.cfg.phase_steps:
            self.failed = f"phase {phase.name!r} did not finish in {self.cfg.phase_steps} steps"
            logger.debug("expert: %s", self.failed)

    def _next(self) -> None:
        self.index += 1
        self._goal = None
        self._phase_steps = 0
        self._waited = 0
        if self.phases[self.index - 1].until is not None:
            # a contact stopped the arm short of its goal: continue from where it is
            self.q_cmd = self.env.arm_qpos()


"""Scripted expert for the ten ``libero_goal`` tasks on OSC_POSE actions.

Which task it is comes from the BDDL goal (``parse_goal``), not from the index: each goal
predicate maps to one *skill*, and every skill is a list of small phases (``Phase``) that the
expert runs in order. A phase is a proportional controller on the EE position (``a = err /
OSC_STEP``, clipped to the phase's speed) and orientation (world-frame rotation error /
``OSC_ROT_STEP``) towards a target it recomputes every step, with a gripper command, a done
test, a step budget and an optional check when it ends (a failed check jumps back to an earlier
phase while retries last, else the episode fails). The phase builders are ``approach``-style
moves (``_move_to``), ``_gripper`` (close / release), ``_pull`` (along a drawer's joint axis),
``_push`` (a flat object towards a goal) and ``_twist`` (a knob about its hinge).

Skills, one per goal predicate:

- ``(Open <drawer region>)``: front grasp of the drawer's handle (the hand pitched so the fingers
  point into the drawer and close vertically around the handle bar: from above, the Panda hand
  is too wide for the gap under the drawer above), pull along the joint's opening direction
  until the joint is past LIBERO's open threshold, release, back off.
- ``(In <object> <drawer region>)``: the same opening, then pick-and-place into the opened drawer.
- ``(On <object> <object or region on a fixture>)``: pick-and-place: bowls by the rim (the rim
  point and hand yaw with the least obstruction at the pick and at the place), the wine bottle
  by the neck, boxes (cream cheese) across their short side; carried high enough to clear what
  lies under the path (vertical rays; an L-shaped path when a straight one passes over a tall
  fixture), lowered until the object's bottom nears the surface under it, released.
- ``(On <bottle> <region of a wine rack>)``: pick it by the neck, turn the hand so the bottle
  lies along the rack's sloped shelf (its bottom towards the lip the region sits on), lower it
  onto the shelf along the board's normal, release, slide the hand off along the bottle.
- ``(On <flat object> <table region>)`` or an instruction saying "push": push it with the
  closed fingers from behind, re-aiming at the goal every step.
- ``(Turnon <stove>)``: pinch the knob's bar over its hinge and yaw the hand past LIBERO's
  turn-on angle.

The expert is privileged: it reads object poses, site poses and joint positions from the world's
simulator state. Success is only ever the benchmark's own check (``world.success()``).
The interface is ``sim.libero.expert.LiberoExpert``'s (``reset``, ``act``, ``observe``,
``done``, ``failed``, ``phase``, ``in_transit``), so ``sim.demos.record_demo`` records it.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.libero.rays import height_under, robot_bodies

logger = logging.getLogger(__name__)

OSC_STEP = 0.05                  # OSC_POSE output_max: metres of goal offset per unit action
OSC_ROT_STEP = 0.5               # radians of goal rotation per unit rotation action
FINGER_TIP = 0.009               # EE point (grip site) above the fingertips [m], along the approach
HAND_BOTTOM = 0.031              # EE point to the bottom of the hand (palm) [m]
FINGER_OPEN_OUT = 0.053          # EE axis to an open finger's outer face [m]
HAND_HALF = (0.10, 0.035)        # hand footprint half sizes: along / across the closing axis [m]
SKILLS = ("open_drawer", "drawer_place", "place", "rack_place", "push", "turn_on")


# ---------------------------------------------------------------------------- goal parsing
@dataclass(frozen=True)
class GoalSpec:
    """What a BDDL goal asks, in LIBERO ids: ``skill`` (one of ``SKILLS``), the moved ``obj``
    (or None), the ``target`` (an object id or a region/site name, or None) and the articulated
    ``fixture`` (cabinet, stove) where one is involved."""

    skill: str
    obj: str | None = None
    target: str | None = None
    fixture: str | None = None


def _region_parent(region: str, regions: dict) -> str | None:
    info = regions.get(region)
    return info.get("target") if info else None


def parse_goal(goal_state: list, objects: dict, fixtures: dict, regions: dict,
               language: str = "") -> GoalSpec:
    """The skill a single-predicate BDDL goal needs (``parsed_problem`` fields of LIBERO's
    ``robosuite_parse_problem``: ``goal_state``, ``objects``, ``fixtures``, ``regions`` and the
    instruction). Raises ``ValueError`` for goals the expert has no skill for."""
    if len(goal_state) != 1:
        raise ValueError(f"the goal expert handles one goal predicate, got {goal_state}")
    pred = [str(x).lower() for x in goal_state[0]]
    movable = {n for names in objects.values() for n in names}
    fixture_of = {n: cat for cat, names in fixtures.items() for n in names}
    lang = " ".join(language) if isinstance(language, list) else str(language)
    if pred[0] == "open" and len(pred) == 2:
        return GoalSpec("open_drawer", target=pred[1], fixture=_region_parent(pred[1], regions))
    if pred[0] == "turnon" and len(pred) == 2:
        return GoalSpec("turn_on", fixture=pred[1])
    if pred[0] == "in" and len(pred) == 3:
        parent = _region_parent(pred[2], regions)
        if parent in fixture_of and "cabinet" in fixture_of[parent]:
            return GoalSpec("drawer_place", obj=pred[1], target=pred[2], fixture=parent)
        return GoalSpec("place", obj=pred[1], target=pred[2], fixture=parent)
    if pred[0] == "on" and len(pred) == 3:
        obj, target = pred[1], pred[2]
        if target in movable:
            return GoalSpec("place", obj=obj, target=target)
        parent = _region_parent(target, regions)
        on_table = parent is not None and fixture_of.get(parent) == "table"
        if re.search(r"\bpush", lang.lower()) or (on_table and "plate" in obj):
            return GoalSpec("push", obj=obj, target=target, fixture=parent)
        if parent is not None and "rack" in fixture_of.get(parent, ""):
            return GoalSpec("rack_place", obj=obj, target=target, fixture=parent)
        return GoalSpec("place", obj=obj, target=target, fixture=parent)
    raise ValueError(f"no skill for the goal {goal_state}")


def goal_of_world(world) -> GoalSpec:
    """``parse_goal`` on the world's own parsed BDDL problem."""
    p = world.inner.parsed_problem
    return parse_goal(p["goal_state"], p["objects"], p["fixtures"], p["regions"],
                      p.get("language_instruction", world.task.instruction))


# ---------------------------------------------------------------------------- config / phases
@dataclass
class GoalExpertConfig:
    """Gains and geometry (metres, steps).

    tol: position tolerance of a move; rot_tol: largest rotation action still "aligned".
    hover: height above a grasp point to descend from; clearance: the carried object's bottom
    above what lies under its path; place_height: the object's bottom above the surface at
    release. rim_radius / bowl_grasp: where a bowl is pinched (from its centre, above its
    bottom); neck_below_top: EE below the bottle's top; box_grasp: EE above a box's bottom.
    pull_margin: past the joint's open threshold [m]; twist: knob turn past its threshold [rad].
    phase_steps: a move that has not converged by then moves on; stall_steps / stall_dist:
    so does one whose EE moved less than that over that many steps. retries: re-grasps (and
    re-tried push legs). push_stall_steps: a push leg whose object moved under 3 mm over that
    many steps is retried.
    """

    tol: float = 0.006
    rot_tol: float = 0.08
    hover: float = 0.05
    clearance: float = 0.04
    place_height: float = 0.01
    rim_radius: float = 0.048
    bowl_grasp: float = 0.035
    neck_below_top: float = 0.025
    box_grasp: float = 0.012
    push_height: float = -0.006
    push_stall_steps: int = 12
    rack_up: float = 0.015
    rack_side: float = 0.065
    pull_margin: float = 0.012
    twist: float = 0.35
    close_steps: int = 10
    release_steps: int = 8
    phase_steps: int = 70
    stall_steps: int = 6
    stall_dist: float = 0.0015
    retries: int = 2
    max_action: float = 1.0
    max_rot_action: float = 1.0

    def __post_init__(self) -> None:
        for name in ("tol", "hover", "clearance", "rim_radius"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not 0 < self.max_action <= 1:
            raise ValueError(f"max_action must be in (0, 1], got {self.max_action}")


@dataclass
class Phase:
    """One controller of a skill. ``target() -> (3,)`` EE position [m]; ``rot() -> Rotation``
    (None: keep the last phase's orientation); ``until()`` ends it (default: target reached and
    orientation aligned); ``steps`` fixes its length instead; ``check()`` runs when it ends and
    returns a failure text or None; a failure jumps back to phase ``retry`` while retries last.
    ``enter()`` runs once when the phase starts (to freeze targets). ``transit``: free-space
    motion (recording noise would not spoil the demo)."""

    name: str
    target: Callable[[], np.ndarray]
    gripper: float = -1.0
    rot: Callable[[], object] | None = None
    until: Callable[[], bool] | None = None
    steps: int | None = None
    max_steps: int | None = None
    speed: float = 1.0
    tol: float | None = None
    check: Callable[[], str | None] | None = None
    retry: str | None = None
    enter: Callable[[], None] | None = None
    stall_ends: bool = True
    transit: bool = False


def rotation_error(target, current) -> np.ndarray:
    """World-frame axis-angle ``(3,)`` taking ``current`` to ``target`` (scipy Rotations)."""
    return (target * current.inv()).as_rotvec()


def move_action(ee: np.ndarray, target: np.ndarray, rot_err: np.ndarray, gripper: float,
                speed: float = 1.0, max_rot: float = 1.0) -> np.ndarray:
    """The OSC_POSE action ``(7,)`` that puts the controller's goal at ``target`` (clipped to
    ``speed``) and turns by ``rot_err`` (clipped to ``max_rot``), with the gripper command."""
    a = np.zeros(7)
    a[:3] = np.clip((np.asarray(target) - np.asarray(ee)) / OSC_STEP, -speed, speed)
    a[3:6] = np.clip(np.asarray(rot_err) / OSC_ROT_STEP, -max_rot, max_rot)
    a[6] = gripper
    return a


# ---------------------------------------------------------------------------- the expert
class GoalExpert:
    """Scripted expert for a ``LiberoWorld`` of libero_goal; see the module docstring."""

    def __init__(self, world, config: GoalExpertConfig | None = None):
        self.world = world
        self.cfg = config or GoalExpertConfig()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        from scipy.spatial.transform import Rotation

        w = self.world
        self.goal = goal_of_world(w)
        self.readable = {v: k for k, v in w.libero_names.items()}
        self.home_rot = Rotation.from_quat(w.ee_quat())
        self.rot_ref = self.home_rot
        self.failed: str | None = None
        self.retries_left = self.cfg.retries
        self.mem: dict = {}
        self.history: list[np.ndarray] = []
        self.plan: list[Phase] = self._build_plan()
        self.k = 0
        self._enter(0)

    @property
    def phase(self) -> str:
        return "done" if self.k >= len(self.plan) else self.plan[self.k].name

    @property
    def done(self) -> bool:
        return self.k >= len(self.plan) or self.failed is not None

    @property
    def in_transit(self) -> bool:
        return not self.done and self.plan[self.k].transit

    def _enter(self, k: int) -> None:
        self.k, self.phase_step = k, 0
        self.history = []
        if k < len(self.plan):
            p = self.plan[k]
            if p.rot is not None:
                self.rot_ref = p.rot()
            if p.enter is not None:
                p.enter()
            logger.debug("goal expert phase %s", p.name)

    # ------------------------------------------------------------------ control
    def _rot_err(self) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        return rotation_error(self.rot_ref, Rotation.from_quat(self.world.ee_quat()))

    def act(self) -> np.ndarray:
        """The next action ``(7,)`` for the current phase."""
        if self.done:
            a = np.zeros(7)
            a[6] = -1.0
            return a
        p = self.plan[self.k]
        return move_action(self.world.ee_position(), p.target(), self._rot_err(), p.gripper,
                           p.speed * self.cfg.max_action, self.cfg.max_rot_action)

    def _stalled(self) -> bool:
        n = self.cfg.stall_steps
        if self.phase_step < n + 4 or len(self.history) <= n:
            return False
        return float(np.linalg.norm(self.history[-1] - self.history[-1 - n])) < self.cfg.stall_dist

    def observe(self) -> None:
        """Advance the plan from the world's state after the last step."""
        if self.done:
            return
        cfg, p = self.cfg, self.plan[self.k]
        self.phase_step += 1
        ee = self.world.ee_position()
        self.history = (self.history + [ee])[-(cfg.stall_steps + 1):]
        if p.steps is not None:
            finished = self.phase_step >= p.steps
        elif p.until is not None:
            finished = bool(p.until())
        else:
            tol = cfg.tol if p.tol is None else p.tol
            finished = (np.linalg.norm(p.target() - ee) < tol
                        and np.abs(self._rot_err()).max() / OSC_ROT_STEP < cfg.rot_tol)
        limit = p.max_steps or cfg.phase_steps
        if not finished and p.steps is None:
            finished = self.phase_step >= limit or (p.stall_ends and self._stalled())
        if not finished:
            return
        why = p.check() if p.check is not None else None
        if why is None:
            self._enter(self.k + 1)
            return
        if p.retry is not None and self.retries_left > 0:
            self.retries_left -= 1
            logger.debug("goal expert retry from %s: %s", p.name, why)
            self._enter(next(i for i, q in enumerate(self.plan) if q.name == p.retry))
        else:
            self.failed = f"{p.name}: {why}"

    # ------------------------------------------------------------------ simulator reads
    def _obj(self, libero_id: str) -> str:
        return self.readable[libero_id]

    def _pos(self, libero_id: str) -> np.ndarray:
        return self.world.object_position(self._obj(libero_id))

    def _extent(self, libero_id: str) -> tuple[np.ndarray, np.ndarray]:
        return self.world.object_extent(self._obj(libero_id))

    def _site(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        import mujoco

        m, d = self.world.model, self.world.data
        s = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, name)
        if s < 0:
            raise ValueError(f"no site {name!r} in {self.world.task_name}")
        return d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy()

    def _joint(self, name: str) -> tuple[int, int]:
        """(joint id, qpos address)."""
        import mujoco

        j = mujoco.mj_name2id(self.world.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise ValueError(f"no joint {name!r} in {self.world.task_name}")
        return j, int(self.world.model.jnt_qposadr[j])

    def _qpos(self, joint: str) -> float:
        return float(self.world.data.qpos[self._joint(joint)[1]])

    def _height_under(self, xy, top: float, exclude: set[int]) -> float:
        """Height [m] of the highest collision geom under ``xy`` below ``top`` (bodies in
        ``exclude`` and the robot skipped: ``sim.libero.rays``); the table's height if nothing."""
        z = height_under(self.world.model, self.world.data, xy, top, exclude | self._robot)
        return 0.9 if z is None else z

    def _max_height(self, center, half_along, half_across, axis, top, exclude, n=(5, 3)) -> float:
        """Highest surface under a rectangle around ``center`` (xy), ``axis`` (2,) its long
        direction."""
        axis = np.asarray(axis, dtype=float)
        perp = np.array([-axis[1], axis[0]])
        best = -np.inf
        for u in np.linspace(-half_along, half_along, n[0]):
            for v in np.linspace(-half_across, half_across, n[1]):
                best = max(best, self._height_under(np.asarray(center[:2]) + u * axis + v * perp, top, exclude))
        return best

    # ------------------------------------------------------------------ plan
    def _build_plan(self) -> list[Phase]:
        from scipy.spatial.transform import Rotation

        self._robot = robot_bodies(self.world.model)
        g = self.goal
        f0 = self._finger_axis()
        self.f0 = f0
        self.yaw_of = lambda yaw: Rotation.from_rotvec([0.0, 0.0, yaw]) * self.home_rot
        if g.skill == "open_drawer":
            return self._drawer_skill(g.target)
        if g.skill == "drawer_place":
            drawer = self._drawer_skill(g.target)
            return self._clear_drawer_path(g.obj) + drawer + self._pick_place(g.obj, g.target, drawer=g.target)
        if g.skill == "place":
            return self._pick_place(g.obj, g.target)
        if g.skill == "rack_place":
            return self._rack_skill(g.obj, g.target, g.fixture)
        if g.skill == "push":
            return self._push_skill(g.obj, g.target)
        if g.skill == "turn_on":
            return self._knob_skill(g.fixture)
        raise ValueError(f"unknown skill {g.skill!r}; choose from {list(SKILLS)}")

    def _finger_axis(self) -> np.ndarray:
        import mujoco

        w = self.world
        ids = [mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, n)
               for n in ("gripper0_leftfinger", "gripper0_rightfinger")]
        if min(ids) < 0:
            return np.array([0.0, 1.0])
        v = w.data.xpos[ids[1]][:2] - w.data.xpos[ids[0]][:2]
        return v / max(float(np.linalg.norm(v)), 1e-9)

    def _axis_at(self, yaw: float) -> np.ndarray:
        c, s = np.cos(yaw), np.sin(yaw)
        f = self.f0
        return np.array([c * f[0] - s * f[1], s * f[0] + c * f[1]])

    def _yaw_for_axis(self, axis) -> float:
        """Yaw from the home orientation that closes the fingers along ``axis`` (2,), folded
        into [-pi/2, pi/2] (the hand is symmetric)."""
        yaw = np.arctan2(axis[1], axis[0]) - np.arctan2(self.f0[1], self.f0[0])
        return float((yaw + np.pi / 2) % np.pi - np.pi / 2)

    def _move_to(self, name, target, gripper=-1.0, rot=None, **kw) -> Phase:
        if not callable(target):
            fixed = np.asarray(target, dtype=float)
            target = lambda: fixed          # noqa: E731
        return Phase(name, target, gripper, rot, **kw)

    def _gripper(self, name, gripper, steps, hold: str) -> Phase:
        """Hold the EE where the phase started while the gripper closes / opens."""
        def enter():
            self.mem[hold] = self.world.ee_position()
        return Phase(name, lambda: self.mem[hold], gripper, steps=steps, enter=enter)

    # ------------------------------------------------------------------ skill: drawer
    def _drawer(self, region: str) -> dict:
        """Joint, opening direction (unit (3,) world), threshold and handle geom of the drawer
        that carries ``region``."""
        import mujoco

        w = self.world
        inner = w.inner
        site = inner.object_sites_dict[region]
        joint = site.joints[0]
        parent = inner.get_object(site.parent_name)
        j, adr = self._joint(joint)
        m, d = w.model, w.data
        open_ranges = parent.object_properties["articulation"]["default_open_ranges"]
        sign = float(np.sign(np.mean(open_ranges)))
        direction = d.xaxis[j] * sign                   # where the drawer moves as it opens
        threshold = max(open_ranges) if sign < 0 else min(open_ranges)
        body = int(m.jnt_bodyid[j])
        geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == body and m.geom_contype[g]]
        handle = max(geoms, key=lambda g: float(d.geom_xpos[g] @ direction))
        return {"joint": joint, "dir": direction, "threshold": threshold, "sign": sign,
                "handle": handle, "body": body, "name": mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)}

    def _drawer_skill(self, region: str) -> list[Phase]:
        """Front grasp of the handle, pull along the opening direction, release, back off."""
        from scipy.spatial.transform import Rotation

        cfg, w = self.cfg, self.world
        dr = self._drawer(region)
        self.mem["drawer"] = dr
        dvec = dr["dir"]
        # approach axis (the eef frame's z) from home (pointing down) to pointing into the drawer
        a0 = self.home_rot.apply([0.0, 0.0, 1.0])
        want = -dvec / np.linalg.norm(dvec)
        cross = np.cross(a0, want)
        ang = float(np.arctan2(np.linalg.norm(cross), a0 @ want))
        front = Rotation.from_rotvec(cross / max(np.linalg.norm(cross), 1e-9) * ang) * self.home_rot

        def handle() -> np.ndarray:
            return w.data.geom_xpos[dr["handle"]].copy()

        def grasp_point() -> np.ndarray:
            return handle() - dvec * (0.012 - FINGER_TIP)     # fingertips 12 mm past the bar's axis

        def opened() -> bool:
            q = self._qpos(dr["joint"])
            return q * dr["sign"] > abs(dr["threshold"]) + cfg.pull_margin

        def pull_target() -> np.ndarray:
            return w.ee_position() + dvec * 0.04

        def check_open() -> str | None:
            return None if opened() else f"drawer joint at {self._qpos(dr['joint']):.3f}"

        stage = lambda: handle() + dvec * 0.12 + np.array([0.0, 0.0, 0.03])   # noqa: E731
        return [
            self._move_to("drawer_stage", stage, -1.0, rot=lambda: front, max_steps=90, transit=True,
                          tol=0.01),
            self._move_to("drawer_approach", lambda: handle() + dvec * 0.07, -1.0, max_steps=50),
            self._move_to("drawer_insert", grasp_point, -1.0, speed=0.4, tol=0.004, max_steps=50),
            self._gripper("drawer_close", 1.0, cfg.close_steps, "drawer_hold"),
            Phase("drawer_pull", pull_target, 1.0, until=opened, speed=0.5, max_steps=90,
                  stall_ends=False, check=check_open, retry="drawer_stage"),
            self._gripper("drawer_release", -1.0, cfg.release_steps, "drawer_release"),
            self._move_to("drawer_back", lambda: self.mem["drawer_release"] + dvec * 0.06
                          + np.array([0.0, 0.0, 0.04]), -1.0, max_steps=30, tol=0.02),
            # up and pointing down again before anything else: a hand turning or passing beside
            # the open drawer pushes it shut
            self._move_to("drawer_clear", lambda: self.mem["drawer_release"] + dvec * 0.08
                          + np.array([0.0, 0.0, 0.10]), -1.0, rot=lambda: self.home_rot, max_steps=30,
                          tol=0.03, transit=True),
        ]

    def _drawer_footprint(self, dr: dict) -> tuple[np.ndarray, np.ndarray]:
        """xy box ``(lo (2,), hi (2,))`` the drawer will cover once pulled open."""
        m, d = self.world.model, self.world.data
        lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
        for g in range(m.ngeom):
            if int(m.geom_bodyid[g]) != dr["body"]:
                continue
            R = d.geom_xmat[g].reshape(3, 3)
            c = d.geom_xpos[g] + R @ m.geom_aabb[g][:3]
            half = np.abs(R) @ m.geom_aabb[g][3:]
            lo, hi = np.minimum(lo, (c - half)[:2]), np.maximum(hi, (c + half)[:2])
        travel = dr["dir"][:2] * (abs(dr["threshold"]) + self.cfg.pull_margin + 0.005)
        return np.minimum(lo, lo + travel), np.maximum(hi, hi + travel)

    def _clear_drawer_path(self, obj: str) -> list[Phase]:
        """Phases that push ``obj`` out from under where the opened drawer will be (its hand
        could not reach it there), or none when it is clear already."""
        dr = self.mem["drawer"]
        lo, hi = self._drawer_footprint(dr)
        r = self._radius(obj)
        need = 0.065                     # a far-side rim grasp: the hand reaches ~5 cm past the centre

        def dist(xy) -> float:
            return float(np.linalg.norm(np.maximum(np.maximum(lo - xy, xy - hi), 0.0)))

        c = self._pos(obj)[:2]
        if dist(c) >= need:
            return []
        others = [o for o in self.world.inner.objects_dict if o != obj]
        best = None
        for ang in np.linspace(0, 2 * np.pi, 16, endpoint=False):
            u = np.array([np.cos(ang), np.sin(ang)])
            for step in np.arange(0.02, 0.09, 0.01):
                end = c + u * step
                if dist(end) < need:
                    continue
                room = min((self._box_dist(end, o) - r for o in others), default=1.0)
                if room < 0.01:
                    break
                key = (step, -room)
                if best is None or key < best[0]:
                    best = (key, end)
                break
        if best is None:
            return []
        end = best[1] + (best[1] - c) / max(np.linalg.norm(best[1] - c), 1e-9) * 0.01
        self.mem["nudge_to"] = end
        return self._push(obj, [end], "behind", "nudge", done_tol=0.012)

    # ------------------------------------------------------------------ skill: pick and place
    def _grasp_kind(self, obj: str) -> str:
        if "bowl" in obj:
            return "rim"
        if "bottle" in obj:
            return "neck"
        return "box"

    def _place_xy(self, obj: str, target: str, drawer: str | None) -> Callable[[], np.ndarray]:
        """Where the object's origin goes (xy), recomputed when asked."""
        w = self.world
        if target in w.inner.objects_dict:
            return lambda: self._pos(target)[:2]
        if drawer is not None:
            dr = self.mem["drawer"]

            def inside() -> np.ndarray:
                # the drawer's open part: the bowl's far edge clear of the cabinet's front
                site, _ = self._site(target)
                h = w.data.geom_xpos[dr["handle"]]
                r = 0.5 * float(np.max(self.mem["obj_size"][:2]))
                xy = h[:2] - dr["dir"][:2] * (0.040 + r + 0.012)
                # across the drawer: the region's centre, shifted away from the finger side
                across = np.array([-dr["dir"][1], dr["dir"][0]])
                c = site[:2]
                off = float((c - xy) @ across)
                shift = -0.02 * float(np.sign(self.mem.get("axis_out", np.zeros(2)) @ across))
                return xy + across * (off + shift)
            return inside
        return lambda: self._site(target)[0][:2]

    def _pick(self, obj: str, place_xy: Callable[[], np.ndarray], drawer: str | None = None) -> list[Phase]:
        """Approach, descend, close and lift ``obj`` (its grasp chosen for the place at
        ``place_xy() -> (2,)``, lifted to the carry height of the route there). Leaves in ``mem``:
        ``grasp_ee`` (EE at the close), ``z0`` (the object's bottom then), ``route``, ``hold``
        (EE minus the object's centre, xy, once lifted) and ``yaw``."""
        cfg, w = self.cfg, self.world
        kind = self._grasp_kind(obj)
        body = w._by_libero[obj].body_id
        lo, hi = self._extent(obj)
        self.mem["obj_size"] = hi - lo

        def choose() -> None:
            lo, hi = self._extent(obj)
            c = np.r_[(lo[:2] + hi[:2]) / 2, lo[2]]
            if kind == "rim":
                best = None
                for yaw in (0.0, np.pi / 4, np.pi / 2, 3 * np.pi / 4):
                    f = self._axis_at(yaw)
                    for s in (1.0, -1.0):
                        axis = s * f
                        if (yaw, s) in self.mem.setdefault("tried", set()) and len(self.mem["tried"]) < 8:
                            continue
                        ee = c + np.r_[cfg.rim_radius * axis, cfg.bowl_grasp]
                        key = self._grasp_cost(ee, axis, body, place_xy, c)
                        if best is None or key < best[0]:
                            best = (key, yaw, s, axis, ee)
                _, yaw, s, axis, ee = best
                self.mem["tried"].add((yaw, s))
                self.mem["axis_out"] = axis
            elif kind == "neck":
                yaw = 0.0
                ee = np.r_[(lo[:2] + hi[:2]) / 2, hi[2] - cfg.neck_below_top]
            else:
                R = w.object_rotation(self._obj(obj))
                size = self._body_size(obj)
                short = R[:2, int(np.argmin(size[:2]))]
                yaw = self._yaw_for_axis(short / max(np.linalg.norm(short), 1e-9))
                ee = np.r_[(lo[:2] + hi[:2]) / 2, lo[2] + cfg.box_grasp]
            self.mem["yaw"] = yaw
            self.mem["grasp"] = ee
            self.mem["z0"] = float(lo[2])

        def grasp_target() -> np.ndarray:
            return self.mem["grasp"]

        def hover_target() -> np.ndarray:
            # travel at the current height until over the grasp, then down to the hover point
            g = self.mem["grasp"]
            ee = w.ee_position()
            z = g[2] + cfg.hover
            if self.mem.get("high_approach") and np.linalg.norm(ee[:2] - g[:2]) > 0.03:
                z = max(z, self.mem["approach_z"])
            return np.r_[g[:2], z]

        def lift_enter() -> None:
            route = self._route(obj, body, place_xy(), drawer)
            self.mem["route"] = route

        def lift_target() -> np.ndarray:
            g = self.mem["grasp_ee"]
            return np.r_[g[:2], self.mem["route"]["carry_z"]]

        def check_lift() -> str | None:
            lo, _ = self._extent(obj)
            rise = w.ee_position()[2] - self.mem["grasp_ee"][2]
            if lo[2] - self.mem["z0"] < max(0.02, 0.5 * rise):
                return f"the {obj} did not come up with the gripper"
            self.mem["hold"] = (w.ee_position() - self._pos(obj))[:2]
            return None

        def close_enter() -> None:
            self.mem["grasp_ee"] = w.ee_position()

        def approach_enter() -> None:
            choose()
            self.mem["approach_z"] = float(w.ee_position()[2])
            self.mem["high_approach"] = drawer is not None
            self.rot_ref = self.yaw_of(self.mem["yaw"])

        return [
            Phase("pick_approach", hover_target, -1.0, enter=approach_enter, transit=True, tol=0.01,
                  max_steps=90),
            self._move_to("pick_descend", grasp_target, -1.0, speed=0.6, max_steps=50),
            Phase("pick_close", lambda: self.mem["grasp_ee"], 1.0, steps=cfg.close_steps, enter=close_enter),
            Phase("pick_lift", lift_target, 1.0, enter=lift_enter, tol=0.012, max_steps=60,
                  check=check_lift, retry="pick_approach"),
        ]

    def _pick_place(self, obj: str, target: str, drawer: str | None = None) -> list[Phase]:
        """``_pick``, carry (through the route's via point), lower until the object's bottom
        nears the surface under it, release, retreat."""
        cfg, w = self.cfg, self.world
        body = w._by_libero[obj].body_id
        place_xy = self._place_xy(obj, target, drawer)
        pick = self._pick(obj, place_xy, drawer)

        def via_target() -> np.ndarray:
            v = self.mem["route"]["via"]
            return np.r_[v + self.mem["hold"], self.mem["route"]["carry_z"]]

        def carry_target() -> np.ndarray:
            return np.r_[place_xy() + self.mem["hold"], self.mem["route"]["carry_z"]]

        def carry_done() -> bool:
            return np.linalg.norm(self._pos(obj)[:2] - place_xy()) < cfg.tol

        def check_held() -> str | None:
            lo, _ = self._extent(obj)
            if w.ee_position()[2] - lo[2] > self.mem["grasp_ee"][2] - self.mem["z0"] + 0.03:
                return f"the {obj} slipped out while carried"
            return None

        def lower_enter() -> None:
            lo, _ = self._extent(obj)
            size = self.mem["obj_size"]
            r = 0.5 * float(np.min(size[:2])) * 0.6
            self.mem["surface"] = self._max_height(self._pos(obj)[:2], r, r, np.array([1.0, 0.0]),
                                                   lo[2] - 0.002, {body}, n=(3, 3))

        def lower_target() -> np.ndarray:
            ee = w.ee_position()
            lo, _ = self._extent(obj)
            xy = ee[:2] + place_xy() - self._pos(obj)[:2]
            return np.r_[xy, ee[2] + self.mem["surface"] + cfg.place_height - lo[2]]

        def lowered() -> bool:
            lo, _ = self._extent(obj)
            return lo[2] - self.mem["surface"] < cfg.place_height + 0.004

        def release_enter() -> None:
            self.mem["release_ee"] = w.ee_position()

        return pick + [
            Phase("carry_via", via_target, 1.0, tol=0.015, check=check_held, retry="pick_approach",
                  transit=True, max_steps=80),
            Phase("carry", carry_target, 1.0, until=carry_done, check=check_held, retry="pick_approach",
                  transit=True, max_steps=90),
            Phase("place_lower", lower_target, 1.0, until=lowered, enter=lower_enter, speed=0.8,
                  max_steps=60),
            Phase("place_release", lambda: self.mem["release_ee"], -1.0, steps=cfg.release_steps,
                  enter=release_enter),
            Phase("place_retreat", lambda: self.mem["release_ee"] + np.array([0.0, 0.0, 0.07]), -1.0,
                  tol=0.015, max_steps=30),
        ]

    def _body_size(self, obj: str) -> np.ndarray:
        """Extent ``(3,)`` of the object's collision/visual meshes in its own body frame."""
        import mujoco

        w = self.world
        m, d = w.model, w.data
        name = self._obj(obj)
        b = w._by_name[name].body_id
        R, p = d.xmat[b].reshape(3, 3), d.xpos[b]
        pts = []
        for g, owner in w.geom_owners.items():
            if owner != name or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
                continue
            mid = m.geom_dataid[g]
            v = m.mesh_vert[m.mesh_vertadr[mid]: m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
            world_pts = v @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
            pts.append((world_pts - p) @ R)
        if not pts:
            lo, hi = w.object_extent(name)
            return hi - lo
        P = np.concatenate(pts)
        return P.max(0) - P.min(0)

    def _grasp_cost(self, ee, axis, body, place_xy, center) -> tuple:
        """Obstruction of a rim grasp at ``ee`` closing along ``axis``: the open outer finger's
        footprint and the hand's, at the pick and at the place (the same offset from the
        object's centre), as heights above the fingertips / the palm (<= 0: free)."""
        tip = ee[2] - FINGER_TIP
        palm = ee[2] + HAND_BOTTOM
        out_finger = ee[:2] + axis * (FINGER_OPEN_OUT - 0.007)
        costs = []
        for base, tip_z, palm_z in ((ee[:2], tip, palm), (None, None, None)):
            if base is None:
                try:
                    dst = np.asarray(place_xy())
                except (KeyError, ValueError):
                    continue
                shift = dst - center[:2]
                base = ee[:2] + shift
                surface = self._height_under(dst, 1.6, {body})
                tip_z = surface + (ee[2] - center[2]) - FINGER_TIP + self.cfg.place_height
                palm_z = tip_z + FINGER_TIP + HAND_BOTTOM
                finger = out_finger + shift
            else:
                finger = out_finger
            f_h = self._max_height(finger, 0.007, 0.008, axis, tip_z + 0.3, {body}, n=(3, 3)) - tip_z
            h_h = self._max_height(base, HAND_HALF[0], HAND_HALF[1], axis, palm_z + 0.3, {body}) - palm_z
            costs.append(max(f_h, h_h + 0.005))
        return (round(max(max(costs), -0.01), 3), round(costs[0], 3))

    def _route(self, obj: str, body: int, dst_xy: np.ndarray, drawer: str | None) -> dict:
        """Carry height (EE z) and a via point: the straight path or an L (x first or y first),
        whichever passes over the lowest things; the object's bottom ``clearance`` above them."""
        cfg, w = self.cfg, self.world
        lo, hi = self._extent(obj)
        p = self._pos(obj)[:2]
        r = 0.5 * float(np.max(hi[:2] - lo[:2]))
        below = w.ee_position()[2] - lo[2]               # EE above the object's bottom
        paths = {"straight": [p, dst_xy], "x_first": [p, np.array([dst_xy[0], p[1]]), dst_xy],
                 "y_first": [p, np.array([p[0], dst_xy[1]]), dst_xy]}
        best = None
        for name, pts in paths.items():
            top = -np.inf
            for a, b in zip(pts[:-1], pts[1:], strict=True):
                n = max(2, int(np.linalg.norm(b - a) / 0.03) + 1)
                for t in np.linspace(0.0, 1.0, n):
                    q = a + t * (b - a)
                    top = max(top, self._max_height(q, r, r, np.array([1.0, 0.0]), 1.6, {body}, n=(3, 3)))
            key = (round(top, 2), len(pts))
            if best is None or key < best[0]:
                best = (key, name, pts, top)
        _, name, pts, top = best
        carry_z = top + cfg.clearance + below
        via = pts[1] if len(pts) == 3 else pts[0]
        logger.debug("route %s top %.3f carry_z %.3f", name, top, carry_z)
        return {"carry_z": float(min(carry_z, 1.42)), "via": np.asarray(via, dtype=float), "name": name}

    # ------------------------------------------------------------------ skill: rack
    def _shelf(self, region: str, fixture: str) -> dict:
        """The sloped board of ``fixture`` under the region's site (the box geom with the
        largest face whose mid-plane passes within 2 cm of the site): ``n`` its upward normal,
        ``up`` the uphill direction in its plane, ``along`` its horizontal axis (unit (3,)), and
        ``lip`` the point of its top face under the site (3,) [m]."""
        import mujoco

        w = self.world
        m, d = w.model, w.data
        site, _ = self._site(region)
        owner = self._obj(fixture)
        best = None
        for g, o in w.geom_owners.items():
            if o != owner or m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX or not m.geom_contype[g]:
                continue
            R, size = d.geom_xmat[g].reshape(3, 3), m.geom_size[g]
            k = int(np.argmin(size))
            n = R[:, k] * np.sign(R[2, k])
            height = float((site - d.geom_xpos[g]) @ n)
            area = float(np.prod(np.delete(size, k)))
            if abs(height) < 0.02 and (best is None or area > best[0]):
                best = (area, g, k, n, height)
        if best is None:
            raise ValueError(f"no board of {fixture!r} under {region!r}")
        _, g, k, n, height = best
        R = d.geom_xmat[g].reshape(3, 3)
        in_plane = [R[:, i] for i in range(3) if i != k]
        along = min(in_plane, key=lambda v: abs(v[2]))
        up = np.cross(n, along)
        up = up * np.sign(up[2])
        lip = site - n * (height - m.geom_size[g][k])
        return {"n": n, "up": up, "along": along, "lip": lip}

    def _rack_skill(self, obj: str, target: str, fixture: str) -> list[Phase]:
        """Lay a bottle on a rack's sloped shelf: pick it by the neck, turn the hand so that the
        bottle's axis runs up the slope (its bottom towards the lip), bring its bottom above the
        shelf ``rack_up`` up from the lip, lower it along the board's normal until it touches the
        rack, release, slide the hand off along the bottle's axis."""
        from scipy.spatial.transform import Rotation

        cfg, w = self.cfg, self.world
        sh = self._shelf(target, fixture)
        n, up = sh["n"], sh["up"]
        r = self._radius(obj)
        side = float(np.sign((self._pos(obj) - sh["lip"]) @ sh["along"]) or 1.0)
        bottom = sh["lip"] + up * cfg.rack_up + n * (r + 0.004) + sh["along"] * side * cfg.rack_side
        pick = self._pick(obj, lambda: bottom[:2])
        z = np.array([0.0, 0.0, 1.0])
        tilt = np.cross(z, up)
        tilt = Rotation.from_rotvec(tilt / np.linalg.norm(tilt) * np.arccos(np.clip(z @ up, -1, 1)))

        def laid_rot() -> Rotation:
            return tilt * self.yaw_of(self.mem["yaw"])

        def bottle_to(point: np.ndarray) -> np.ndarray:
            # the EE target that brings the bottle's origin (its bottom) to ``point``
            return w.ee_position() + point - self._pos(obj)

        def touching() -> bool:
            return self._touching(obj, fixture)

        def release_enter() -> None:
            self.mem["release_ee"] = w.ee_position()

        return pick + [
            Phase("rack_tilt", lambda: np.r_[self.mem["grasp_ee"][:2], self.mem["route"]["carry_z"]], 1.0,
                  rot=laid_rot, tol=0.015, max_steps=60),
            Phase("rack_above", lambda: bottle_to(bottom + n * 0.05), 1.0, tol=0.008, max_steps=90,
                  transit=True),
            Phase("rack_lower", lambda: bottle_to(bottom - n * 0.01), 1.0, until=touching, speed=0.3,
                  max_steps=40),
            Phase("rack_release", lambda: self.mem["release_ee"], -1.0, steps=cfg.release_steps,
                  enter=release_enter),
            Phase("rack_retreat", lambda: self.mem["release_ee"] + up * 0.06 + z * 0.03, -1.0,
                  tol=0.015, max_steps=30),
        ]

    def _touching(self, obj: str, fixture: str) -> bool:
        """Whether a collision geom of ``obj`` touches one of ``fixture`` (LIBERO ids)."""
        w = self.world
        owners = w.geom_owners
        a, b = self._obj(obj), self._obj(fixture)
        for c in w.data.contact[: w.data.ncon]:
            pair = {owners.get(int(c.geom1)), owners.get(int(c.geom2))}
            if pair == {a, b}:
                return True
        return False

    # ------------------------------------------------------------------ skill: push
    def _push_goal(self, obj: str, target: str) -> np.ndarray:
        """The point of the target region (its centre or a grid point at 60% of its half size)
        farthest from the other movable objects (what the pushed object would shove)."""
        w = self.world
        site, _ = self._site(target)
        half = np.asarray(w.inner.object_sites_dict[target].size[:2], dtype=float)
        others = [o for o in w.inner.objects_dict if o != obj]
        r = self._radius(obj)
        cands = [site[:2] + np.array([u, v]) * half * 0.6 for u in (-1, 0, 1) for v in (-1, 0, 1)]
        return max(cands, key=lambda c: (round(min(min((self._box_dist(c, o) - r for o in others),
                                                       default=1.0), 0.03), 3),
                                         -np.linalg.norm(c - site[:2])))

    def _radius(self, obj: str) -> float:
        lo, hi = self._extent(obj)
        return 0.5 * float(np.max(hi[:2] - lo[:2]))

    def _box_dist(self, xy, obj: str) -> float:
        """Horizontal distance from ``xy`` to object ``obj``'s bounding box (0 inside)."""
        lo, hi = self._extent(obj)
        d = np.maximum(np.maximum(lo[:2] - xy, xy - hi[:2]), 0.0)
        return float(np.linalg.norm(d))

    def _push_via(self, obj: str, goal: np.ndarray) -> list[np.ndarray]:
        """Waypoints (xy) for the object's centre: straight to the goal, or through one corner
        point when the straight path would sweep over another object (an L along x or y)."""
        start = self._pos(obj)[:2]
        r = self._radius(obj)
        others = [o for o in self.world.inner.objects_dict if o != obj]

        def sweep_clear(a, b) -> float:
            n = max(2, int(np.linalg.norm(b - a) / 0.01) + 1)
            return min((self._box_dist(a + t * (b - a), o) - r for t in np.linspace(0, 1, n)
                        for o in others), default=1.0)

        enough = 0.0
        if sweep_clear(start, goal) >= enough:
            return [goal]
        best = None
        for corner in (np.array([goal[0], start[1]]), np.array([start[0], goal[1]])):
            leg = corner - start
            nrm = np.array([-leg[1], leg[0]]) / max(np.linalg.norm(leg), 1e-9)
            for shift in np.linspace(0.0, 0.06, 13):
                for sgn in (1.0, -1.0):
                    c = corner + sgn * shift * nrm
                    clear = min(sweep_clear(start, c), sweep_clear(c, goal))
                    length = np.linalg.norm(c - start) + np.linalg.norm(goal - c)
                    key = (-min(clear, enough), length)
                    if best is None or key < best[0]:
                        best = (key, [c, goal])
        return best[1]

    def _push(self, obj: str, waypoints: list[np.ndarray], mode: str, tag: str,
              done_tol: float = 0.008) -> list[Phase]:
        """Move ``obj`` through ``waypoints`` (xy of its centre, (2,) each) with the closed
        fingers, one leg per waypoint: lower them behind the object for the leg's direction, push
        re-aimed every step until the object arrives (at a via point: level with it along the
        leg), lift. Turning the pressed hand at a via point rode it up the rim instead. mode
        "inside": the fingertips stand inside a flat object (a plate) and drag it by friction
        (the hand stays above it, clear of fixtures around); "behind": they push a tall object
        from behind, below its widest part. A leg whose object stops moving is retried."""
        lo, hi = self._extent(obj)
        starts = [self._pos(obj)[:2]] + list(waypoints[:-1])
        phases = []
        for i, (start, goal) in enumerate(zip(starts, waypoints, strict=True)):
            name = tag if len(waypoints) == 1 else f"{tag}{i + 1}"
            last = i == len(waypoints) - 1
            phases += self._push_leg(obj, start, goal, lo, hi, mode, name, done_tol if last else None)
        return phases

    def _push_leg(self, obj: str, start: np.ndarray, goal: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  mode: str, tag: str, done_tol: float | None) -> list[Phase]:
        """One leg of ``_push`` from ``start`` to ``goal`` (xy); ``lo`` / ``hi``: the object's
        extent before the push; ``done_tol`` None: a via point."""
        cfg, w = self.cfg, self.world
        r = self._radius(obj)
        if mode == "inside":
            # fingertips pressed a little into the object's floor: friction drags it
            z = lo[2] + cfg.push_height + FINGER_TIP
            stand, lead = -0.01, 0.03
        else:
            z = lo[2] + 0.6 * (hi[2] - lo[2]) + FINGER_TIP - 0.01
            stand, lead = -(r + 0.02), 0.03
        leg = (goal - start) / max(float(np.linalg.norm(goal - start)), 1e-9)
        moved: list[np.ndarray] = []
        tries = [0]

        def direction() -> np.ndarray:
            v = goal - self._pos(obj)[:2]
            return v / max(np.linalg.norm(v), 1e-9)

        def start_xy() -> np.ndarray:
            return self._pos(obj)[:2] + direction() * stand

        def rot():
            # "behind": the fingers close across the push. "inside": near the edge of the arm's
            # reach (the plate at x 0.09, y 0.22) some yaws tilt the hand up off the plate's
            # floor; -90 degrees held it for pushes along y, +90 for pushes along x (measured),
            # and a failed try turns to the next yaw
            d = direction()
            if mode == "inside":
                first = 0 if abs(leg[1]) >= abs(leg[0]) else 1
                return self.yaw_of((-np.pi / 2, np.pi / 2, 0.0)[(first + tries[0]) % 3])
            return self.yaw_of(self._yaw_for_axis(np.array([-d[1], d[0]])))

        def push_target() -> np.ndarray:
            d = direction()
            ee = w.ee_position()
            rel = ee[:2] - self._pos(obj)[:2]
            # keep the fingers on the line through the object's centre and press ahead
            return np.r_[ee[:2] - (rel - (rel @ d) * d) + d * lead, z]

        def arrived() -> bool:
            p = self._pos(obj)[:2]
            if done_tol is not None:
                return bool(np.linalg.norm(p - goal) < done_tol)
            return bool(np.linalg.norm(p - goal) < 0.02 or (p - goal) @ leg > -0.01)

        def off_line() -> bool:
            ee = w.ee_position()
            if mode == "inside":
                lo_, hi_ = self._extent(obj)
                return bool(np.any(ee[:2] < lo_[:2] - 0.005) or np.any(ee[:2] > hi_[:2] + 0.005))
            rel = ee[:2] - self._pos(obj)[:2]
            d = direction()
            return float(np.linalg.norm(rel - (rel @ d) * d)) > 0.03 or rel @ d > 0

        def stuck() -> bool:
            # the object moved under 3 mm in the last push_stall_steps steps
            moved.append(self._pos(obj)[:2])
            n = cfg.push_stall_steps
            return len(moved) > n and float(np.linalg.norm(moved[-1] - moved[-1 - n])) < 0.003

        def check() -> str | None:
            if arrived():
                return None
            tries[0] += 1
            return f"the {obj} is {np.linalg.norm(self._pos(obj)[:2] - goal):.3f} m from the push goal"

        def push_enter() -> None:
            moved.clear()

        def lift_enter() -> None:
            self.mem[f"{tag}_end"] = w.ee_position() + np.array([0.0, 0.0, 0.07])

        return [
            Phase(f"{tag}_above", lambda: np.r_[start_xy(), z + 0.07], 1.0, rot=rot, transit=True,
                  tol=0.01, max_steps=90),
            Phase(f"{tag}_lower", lambda: np.r_[start_xy(), z], 1.0, tol=0.006, speed=0.6, max_steps=40),
            Phase(tag, push_target, 1.0, until=lambda: arrived() or off_line() or stuck(), speed=0.7,
                  max_steps=200, stall_ends=False, check=check, retry=f"{tag}_above", enter=push_enter),
            Phase(f"{tag}_lift", lambda: self.mem[f"{tag}_end"], -1.0, tol=0.015, max_steps=30,
                  enter=lift_enter),
        ]

    def _push_skill(self, obj: str, target: str) -> list[Phase]:
        """Push a flat object into a table region (dragged from inside), around what is in the
        way."""
        goal = self._push_goal(obj, target)
        pts = self._push_via(obj, goal)
        self.mem["push_path"] = pts
        mode = "inside" if (lambda e: e[1][2] - e[0][2])(self._extent(obj)) < 0.03 else "behind"
        return self._push(obj, pts, mode, "push")

    # ------------------------------------------------------------------ skill: knob
    def _knob_skill(self, fixture: str) -> list[Phase]:
        cfg, w = self.cfg, self.world
        obj = w.inner.get_object(fixture)
        joint = obj.joints[0] if obj.joints else next(
            n for n in (w.model.joint(i).name for i in range(w.model.njnt)) if n.startswith(fixture) and
            w.model.jnt_type[w.model.joint(n).id] == 3)
        j, adr = self._joint(joint)
        m, d = w.model, w.data
        axis_pt = d.xanchor[j].copy()
        on = float(min(obj.object_properties["articulation"]["default_turnon_ranges"]))
        knob_body = int(m.jnt_bodyid[j])
        geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) == knob_body and m.geom_contype[g]]
        # the knob's bar: the highest geoms; its top and its long direction
        tops = {g: d.geom_xpos[g][2] + float(np.abs(d.geom_xmat[g].reshape(3, 3)) @ m.geom_size[g] @ np.array([0, 0, 1]))
                for g in geoms}
        top = max(tops.values())
        bar = [g for g in geoms if tops[g] > top - 0.02]
        pts = np.array([d.geom_xpos[g][:2] for g in bar])
        c = axis_pt[:2]
        if len(pts) > 1:
            u, s, vt = np.linalg.svd(pts - pts.mean(0))
            long_dir = vt[0]
        else:
            long_dir = np.array([1.0, 0.0])
        across = np.array([-long_dir[1], long_dir[0]])
        yaw0 = self._yaw_for_axis(across)
        ee_z = top - 0.022 + FINGER_TIP
        grasp = np.r_[c, ee_z]
        angle = on + cfg.twist

        def twist_rot():
            from scipy.spatial.transform import Rotation
            return Rotation.from_rotvec([0.0, 0.0, self.mem["twist_from"] + angle]) * self.home_rot

        def turned() -> bool:
            return self._qpos(joint) > on + 0.1

        def check_turn() -> str | None:
            return None if turned() else f"knob at {self._qpos(joint):.2f} rad"

        def twist_target() -> np.ndarray:
            return self.mem["twist_ee"]

        def twist_enter() -> None:
            self.mem["twist_ee"] = w.ee_position()
            self.mem["twist_from"] = yaw0
            self.rot_ref = twist_rot()

        return [
            self._move_to("knob_approach", np.r_[c, ee_z + cfg.hover], -1.0, rot=lambda: self.yaw_of(yaw0),
                          transit=True, tol=0.008, max_steps=90),
            self._move_to("knob_descend", grasp, -1.0, speed=0.5, max_steps=50),
            self._gripper("knob_close", 1.0, cfg.close_steps, "knob_hold"),
            Phase("knob_twist", twist_target, 1.0, until=turned, enter=twist_enter, max_steps=80,
                  stall_ends=False, check=check_turn, retry="knob_approach"),
            self._gripper("knob_release", -1.0, cfg.release_steps, "knob_release"),
            self._move_to("knob_retreat", lambda: self.mem["knob_release"] + np.array([0, 0, 0.07]), -1.0,
                          tol=0.015, max_steps=30),
        ]

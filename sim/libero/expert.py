"""Scripted expert for LIBERO pick-and-place tasks ("pick up the black bowl … and place it on the
plate") on OSC_POSE actions.

It grasps the target bowl by its rim: of the four rim points on the diameters along and across
the fingers' closing axis (the hand yawed 0 or 90 degrees), it takes the one whose outer finger
is least obstructed (vertical rays: drawer walls, cabinet sides), then the one farthest from
other objects; the hand hovers over it, descends, closes, lifts, carries the bowl until the
*bowl's* centre is over the plate's centre, lowers it and lets go. Every phase is a proportional controller on
the EE position that puts the OSC goal at the phase's target (``a = err / OSC_STEP``, clipped),
with the orientation held at the home orientation. Targets come from the world's object poses
(simulator state: the expert is privileged; policies are not).

The interface mirrors ``sim.expert.ScriptedExpert`` (``reset``, ``act``, ``observe``, ``done``,
``failed``, ``phase``, ``in_transit``), so ``sim.demos.record_demo`` records it unchanged.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from sim.libero.rays import height_under, robot_bodies

logger = logging.getLogger(__name__)

OSC_STEP = 0.05                  # OSC_POSE output_max: metres of goal offset per unit action
OSC_ROT_STEP = 0.5               # radians of goal rotation per unit rotation action


@dataclass
class LiberoExpertConfig:
    """Geometry and gains of the bowl-on-plate script (metres, steps).

    rim_radius: horizontal distance from the bowl's centre to where the fingers pinch the wall.
    grasp_height: EE height above the bowl's origin (its bottom) at the grasp; bowl_height: rim
        above the origin (LIBERO's akita black bowl).
    hover: EE height above the bowl's rim while approaching.
    carry_clearance: bowl bottom height above the plate while carrying (and above any support).
    place_height: bowl bottom height above the plate's origin at release.
    max_action / max_rot_action: bound on each position / rotation entry of the action.
    tol / place_tol: position tolerance of a phase's target / of the bowl over the plate.
    close_steps / release_steps: steps holding the gripper command.
    phase_steps: a phase that has not converged by then moves on (or fails, for the grasp); so
        does one whose EE moved less than ``stall_dist`` over ``stall_steps`` steps (blocked).
    clearance_enough: rim points this far from other objects count as free; among free ones
        the one nearest the robot's base wins (reach).
    retries: how many times a missed grasp is retried from the approach (each time at the best
        rim point not tried yet).
    """

    rim_radius: float = 0.048
    bowl_height: float = 0.053
    grasp_height: float = 0.035
    hover: float = 0.08
    carry_clearance: float = 0.10
    place_height: float = 0.02
    max_action: float = 1.0
    tol: float = 0.006
    place_tol: float = 0.006
    close_steps: int = 12
    release_steps: int = 8
    phase_steps: int = 60
    retries: int = 2
    clearance_enough: float = 0.08
    stall_steps: int = 5
    stall_dist: float = 0.002
    rot_gain: float = 1.0
    max_rot_action: float = 1.0

    def __post_init__(self) -> None:
        for name in ("rim_radius", "grasp_height", "hover", "carry_clearance", "tol", "place_tol"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if not 0 < self.max_action <= 1:
            raise ValueError(f"max_action must be in (0, 1], got {self.max_action}")


PHASES = ("approach", "descend", "close", "lift", "carry", "lower", "release", "retreat", "done")


class LiberoExpert:
    """Bowl-on-plate script for a ``sim.libero.world.LiberoWorld``; see the module docstring."""

    def __init__(self, world, config: LiberoExpertConfig | None = None):
        self.world = world
        self.cfg = config or LiberoExpertConfig()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        w = self.world
        roles = list(w.task.targets.values())
        self.bowl, self.plate = roles[0], roles[1]
        self.phase = "approach"
        self.phase_step = 0
        self.failed: str | None = None
        self.retries_left = self.cfg.retries
        self.home_quat = w.ee_quat()
        self.base_xy = self._robot_base_xy()
        self.history: list[np.ndarray] = []
        self.tried: set[tuple[float, float]] = set()
        self.rechosen = False
        self.f0 = self._finger_axis_home()      # at the home orientation, before any yaw
        self.robot = robot_bodies(w.model)
        self.yaw, self.axis = self._choose_grasp()
        self.bowl_z0 = float(w.object_position(self.bowl)[2])

    @property
    def done(self) -> bool:
        return self.phase == "done" or self.failed is not None

    @property
    def in_transit(self) -> bool:
        """Free-space phases (where recording noise would not spoil the demo)."""
        return self.phase in ("approach", "carry", "retreat")

    def _robot_base_xy(self) -> np.ndarray:
        import mujoco

        w = self.world
        b = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "robot0_base")
        return w.data.xpos[b][:2].copy() if b >= 0 else np.array([-0.66, 0.0])

    def _stalled(self) -> bool:
        """The EE moved less than ``stall_dist`` over the last ``stall_steps`` steps."""
        n = self.cfg.stall_steps
        if self.phase_step < n + 3 or len(self.history) <= n:
            return False
        return float(np.linalg.norm(self.history[-1] - self.history[-1 - n])) < self.cfg.stall_dist

    def _finger_axis_home(self) -> np.ndarray:
        """Unit xy direction the fingers close along now (world frame); read once at reset, when
        the hand is at its home orientation (after a yaw it is the yawed axis)."""
        import mujoco

        w = self.world
        ids = [mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, n)
               for n in ("gripper0_leftfinger", "gripper0_rightfinger")]
        if min(ids) < 0:
            return np.array([0.0, 1.0])
        v = w.data.xpos[ids[1]][:2] - w.data.xpos[ids[0]][:2]
        return v / max(float(np.linalg.norm(v)), 1e-9)

    def _obstruction(self, point: np.ndarray, axis: np.ndarray) -> float:
        """Height [m] above the grasp point of the highest thing (other than the bowl and the
        robot) under the outer finger when the hand grasps at ``point`` (3,) closing along
        ``axis`` (2,): vertical rays onto a few points of the finger's footprint."""
        import mujoco

        w = self.world
        bowl_body = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, w.objects[self.bowl])
        skip = {bowl_body} | self.robot
        perp = np.array([-axis[1], axis[0]])
        worst = -1.0
        for along in (0.03, 0.045, 0.06):
            for across in (-0.012, 0.0, 0.012):
                xy = point[:2] + along * axis + across * perp
                z = height_under(w.model, w.data, xy, point[2] + 0.3, skip)
                if z is not None:
                    worst = max(worst, z - float(point[2]))
        return worst

    def _choose_grasp(self) -> tuple[float, np.ndarray]:
        """(yaw [rad] about world z from the home orientation, finger axis (2,) pointing from the
        bowl's centre to the rim point): the rim point whose outer finger is least obstructed
        (drawer walls, cabinet sides), then the highest (a tilted bowl), then the one with room
        around it (other movable objects), then the nearest to the robot's base."""
        w, cfg = self.world, self.cfg
        lo, hi = w.object_extent(self.bowl)
        c = np.r_[(lo[:2] + hi[:2]) / 2, hi[2] - cfg.bowl_height]
        f0 = self.f0
        # movable neighbours only, and not what the bowl rests on
        others = [w.object_position(n)[:2] for n in w.libero_names
                  if n != self.bowl and n not in w.fixtures
                  and np.linalg.norm(w.object_position(n)[:2] - c[:2]) > 0.03]
        best = None
        for yaw in (0.0, np.pi / 2):
            cy, sy = np.cos(yaw), np.sin(yaw)
            f = np.array([cy * f0[0] - sy * f0[1], sy * f0[0] + cy * f0[1]])
            for s in (1.0, -1.0):
                axis = s * f
                p = c + np.r_[cfg.rim_radius * axis, cfg.grasp_height]
                blocked = max(self._obstruction(p, axis), -0.02)
                clearance = min((float(np.linalg.norm(p[:2] - o)) for o in others), default=1.0)
                reach = float(np.linalg.norm(p[:2] - self.base_xy))
                # a tilted bowl: its highest rim point (the wall there is the one to pinch)
                key = (round(blocked, 2), -round(self._wall_top(c, axis, hi[2]), 2),
                       -round(min(clearance, cfg.clearance_enough), 2), reach)
                if (yaw, s) in self.tried:
                    key = (1.0,) + key                 # a missed grasp: try the others first
                if best is None or key < best[0]:
                    best = (key, yaw, axis, s)
        self.tried.add((best[1], best[3]))
        self.choice = (best[1], best[3])
        return float(best[1]), best[2]

    def _wall_top(self, centre: np.ndarray, axis: np.ndarray, top: float) -> float:
        """Height [m] of the bowl's wall on the side ``axis`` (2,) points to from ``centre``:
        the highest surface under a few points across the rim there (vertical rays from above
        the bowl's ``top``, the robot skipped). The bounding box's top is one height for every
        side; on a bowl tilted off a ramekin the low side is 1-3 cm lower."""
        heights = [height_under(self.world.model, self.world.data, centre[:2] + r * axis, top + 0.05, self.robot)
                   for r in (0.040, 0.045, 0.050, 0.055)]
        return max((h for h in heights if h is not None), default=float(top))

    def _grasp_point(self) -> np.ndarray:
        """Where the EE pinches the rim: on the rim circle along ``axis`` around the centre of
        the bowl's bounding box, ``bowl_height - grasp_height`` below its top (follows a tilted
        or displaced bowl)."""
        w, cfg = self.world, self.cfg
        lo, hi = w.object_extent(self.bowl)
        rim = np.r_[(lo[:2] + hi[:2]) / 2, hi[2]]
        return rim + np.r_[cfg.rim_radius * self.axis, cfg.grasp_height - cfg.bowl_height]

    def _set_phase(self, phase: str) -> None:
        logger.debug("expert phase %s -> %s", self.phase, phase)
        self.phase, self.phase_step = phase, 0

    # ------------------------------------------------------------------ control
    def _rotation_action(self) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        cur = Rotation.from_quat(self.world.ee_quat())
        target = Rotation.from_rotvec([0.0, 0.0, self.yaw]) * Rotation.from_quat(self.home_quat)
        err = (target * cur.inv()).as_rotvec()
        return np.clip(self.cfg.rot_gain * err / OSC_ROT_STEP, -self.cfg.max_rot_action, self.cfg.max_rot_action)

    def _move(self, target: np.ndarray, gripper: float) -> np.ndarray:
        err = target - self.world.ee_position()
        a = np.zeros(7)
        a[:3] = np.clip(err / OSC_STEP, -self.cfg.max_action, self.cfg.max_action)
        a[3:6] = self._rotation_action()
        a[6] = gripper
        return a

    def _carry_target(self) -> np.ndarray:
        """EE target that puts the carried bowl's centre over the plate's centre."""
        plate = self.world.object_position(self.plate)
        return np.array([plate[0] + self.hold[0], plate[1] + self.hold[1], self.carry_z])

    def act(self) -> np.ndarray:
        """The next action ``(7,)`` for the current phase."""
        w, cfg = self.world, self.cfg
        ee = w.ee_position()
        if self.phase == "approach":
            g = self._grasp_point()
            hover_z = g[2] + cfg.bowl_height - cfg.grasp_height + cfg.hover
            return self._move(np.array([g[0], g[1], hover_z]), -1.0)
        if self.phase == "descend":
            return self._move(self.grasp_target, -1.0)
        if self.phase == "close":
            return self._move(self.grasp_ee, 1.0)
        if self.phase == "lift":
            return self._move(np.array([self.grasp_ee[0], self.grasp_ee[1], self.carry_z]), 1.0)
        if self.phase == "carry":
            return self._move(self._carry_target(), 1.0)
        if self.phase == "lower":
            bowl, plate = w.object_position(self.bowl), w.object_position(self.plate)
            t = np.array([ee[0] + plate[0] - bowl[0], ee[1] + plate[1] - bowl[1],
                          ee[2] + (plate[2] + cfg.place_height - bowl[2])])
            return self._move(t, 1.0)
        if self.phase == "release":
            return self._move(self.release_ee, -1.0)
        if self.phase == "retreat":
            return self._move(self.release_ee + np.array([0.0, 0.0, 0.08]), -1.0)
        a = np.zeros(7)
        a[6] = -1.0
        return a

    def observe(self) -> None:
        """Advance the phase from the world's state after the last step."""
        w, cfg = self.world, self.cfg
        self.phase_step += 1
        ee = w.ee_position()
        self.history = (self.history + [ee])[-(cfg.stall_steps + 1):]
        timeout = self.phase_step >= cfg.phase_steps or self._stalled()
        if self.phase == "approach":
            g = self._grasp_point()
            aligned = np.abs(self._rotation_action()).max() < 0.1
            if (np.linalg.norm(ee[:2] - g[:2]) < cfg.tol * 1.5 and aligned) or timeout:
                if not self.rechosen:
                    # choose again over the bowl: it may have slid or tipped since the reset
                    self.rechosen = True
                    previous = self.choice
                    self.tried.discard(previous)
                    self.yaw, self.axis = self._choose_grasp()
                    if self.choice != previous:
                        self.phase_step = 0
                        return
                self.grasp_target = g          # fixed: the hand must not chase a pushed bowl
                self._set_phase("descend")
        elif self.phase == "descend":
            if np.linalg.norm(ee - self.grasp_target) < cfg.tol or timeout:
                self.grasp_ee = ee.copy()
                self.grasp_top_z = float(w.object_extent(self.bowl)[1][2])
                self._set_phase("close")
        elif self.phase == "close":
            if self.phase_step >= cfg.close_steps:
                plate_z = float(w.object_position(self.plate)[2])
                bowl = w.object_position(self.bowl)
                # carry high enough that the bowl's bottom clears the plate and its own support
                self.carry_z = ee[2] + max(plate_z + cfg.carry_clearance, bowl[2] + 0.08) - bowl[2]
                self.lift_start = (ee[2], float(w.object_extent(self.bowl)[1][2]))
                self._set_phase("lift")
        elif self.phase == "lift":
            # the bowl's top (the gripped rim) follows the hand; its origin may lag while the
            # bowl pivots about its far edge, so the origin is no test of the grasp
            lifted = float(w.object_extent(self.bowl)[1][2]) - self.lift_start[1]
            rise = ee[2] - self.lift_start[0]
            if abs(ee[2] - self.carry_z) < 0.01 or timeout:
                if lifted < 0.5 * rise or lifted < 0.02:
                    self._missed("the bowl did not come up with the gripper")
                else:
                    self.hold = (ee - w.object_position(self.bowl))[:2]
                    self._set_phase("carry")
        elif self.phase == "carry":
            bowl, plate = w.object_position(self.bowl), w.object_position(self.plate)
            # the gripped rim (the bowl's top) stays with the hand; its origin sinks while a bowl
            # hanging from its rim tilts (traced: out of a drawer, libero_spatial/4 init 28)
            top = float(w.object_extent(self.bowl)[1][2])
            if ee[2] - top > self.grasp_ee[2] - self.grasp_top_z + 0.03:
                self._missed("the bowl slipped out while carried")
            elif np.linalg.norm(bowl[:2] - plate[:2]) < cfg.place_tol or timeout:
                self._set_phase("lower")
        elif self.phase == "lower":
            bowl, plate = w.object_position(self.bowl), w.object_position(self.plate)
            if bowl[2] - plate[2] < cfg.place_height + 0.005 or timeout:
                self.release_ee = ee.copy()
                self._set_phase("release")
        elif self.phase == "release":
            if self.phase_step >= cfg.release_steps:
                self._set_phase("retreat")
        elif self.phase == "retreat":
            if ee[2] > self.release_ee[2] + 0.06 or timeout:
                self._set_phase("done")

    def _missed(self, why: str) -> None:
        if self.retries_left > 0:
            self.retries_left -= 1
            self.yaw, self.axis = self._choose_grasp()
            self.rechosen = True
            self.bowl_z0 = float(self.world.object_position(self.bowl)[2])
            logger.debug("expert retry: %s", why)
            self._set_phase("approach")
        else:
            self.failed = why

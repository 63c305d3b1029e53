"""Differential inverse kinematics as a small quadratic program (cvxpy, DPP, OSQP).

Each control step asks for joint velocities ``dq`` (rad/s) that move the tool-centre point
(TCP, a MuJoCo site) along a desired twist ``v = [linear (3), angular (3)]`` (world frame):

    min_dq   || W (J dq - v) ||^2  +  damping ||dq||^2  +  posture || dq - k_p (q_rest - q) ||^2
    s.t.     q_lo <= q + dt dq <= q_hi          (joint-position limits, with a margin)
             -dq_max <= dq <= dq_max             (joint-velocity limits)

``J`` (6, n) is the site Jacobian from ``mujoco.mj_jacSite`` (rows: linear, then angular).
The damping term keeps the solution bounded near singularities (Levenberg-Marquardt style);
the small posture term resolves the arm's redundancy toward a rest configuration.

The problem is built once with ``cp.Parameter`` for everything that changes per step
(``J``, ``v``, ``q``, the limits, the rest posture), checked to be DPP, and re-solved with
warm-started OSQP (about 2 ms on one core).

The controller integrates a *commanded* joint configuration on a private kinematic copy of
the model (``mj_kinematics`` on its own ``MjData``), so the targets it produces do not inherit
the tracking lag of the position servos.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence

import cvxpy as cp
import mujoco
import numpy as np

logger = logging.getLogger(__name__)


@dataclasses.dataclass
class IKConfig:
    """Differential-IK gains and limits.

    dt: integration step, seconds (one control period).
    max_joint_velocity: rad/s, applied to every joint (kept below the Panda's 2.17 rad/s so
        expert motions are smooth and learnable).
    position_gain, orientation_gain: 1/s; the desired twist is ``gain * error`` clipped to
        ``max_linear_speed`` (m/s) and ``max_angular_speed`` (rad/s).
    orientation_weight: weight of the angular rows relative to the linear rows (metres per rad).
    damping: weight of ``||dq||^2``.
    posture_weight, posture_gain: weight and gain (1/s) of the pull toward the rest posture.
    limit_margin: rad kept free inside each joint-position limit.
    eps: OSQP absolute/relative tolerance.
    """

    dt: float = 0.1
    max_joint_velocity: float = 1.2
    position_gain: float = 6.0
    orientation_gain: float = 4.0
    max_linear_speed: float = 0.30
    max_angular_speed: float = 1.5
    orientation_weight: float = 0.3
    damping: float = 1e-3
    posture_weight: float = 1e-4
    posture_gain: float = 1.0
    limit_margin: float = 0.02
    eps: float = 1e-6

    def __post_init__(self) -> None:
        positive = ("dt", "max_joint_velocity", "position_gain", "orientation_gain",
                    "max_linear_speed", "max_angular_speed", "eps")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"IKConfig.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("orientation_weight", "damping", "posture_weight", "posture_gain",
                     "limit_margin"):
            if getattr(self, name) < 0:
                raise ValueError(f"IKConfig.{name} must be >= 0, got {getattr(self, name)!r}")
        if self.damping == 0 and self.posture_weight == 0:
            raise ValueError("IKConfig: damping and posture_weight are both 0; the QP would be "
                             "singular at kinematic singularities, set damping > 0 (e.g. 1e-3)")


def top_down_rotation(yaw: float) -> np.ndarray:
    """Rotation (3, 3) whose z axis points straight down and whose x axis has heading ``yaw``.

    Columns are the frame axes in world coordinates: x = (cos, sin, 0), z = (0, 0, -1),
    y = z cross x.
    """
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def rotation_error(r_desired: np.ndarray, r_current: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) of ``r_desired @ r_current.T`` (world frame, radians).

    Rotating the current frame about this axis by its norm gives the desired frame.
    """
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, (r_desired @ r_current.T).reshape(-1))
    err = np.empty(3)
    mujoco.mju_quat2Vel(err, quat, 1.0)
    return err


def clip_norm(v: np.ndarray, max_norm: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v if n <= max_norm else v * (max_norm / n)


class VelocityQP:
    """The DPP-parameterized QP for one step; ``solve(J, twist, q) -> dq``.

    n: number of controlled joints. joint_limits: (n, 2) [low, high] rad.
    """

    def __init__(self, n: int, joint_limits: np.ndarray, cfg: IKConfig) -> None:
        joint_limits = np.asarray(joint_limits, dtype=float)
        if joint_limits.shape != (n, 2) or np.any(joint_limits[:, 0] >= joint_limits[:, 1]):
            raise ValueError(f"joint_limits must be ({n}, 2) with low < high, got "
                             f"{joint_limits.tolist()}")
        self.n, self.cfg = n, cfg
        margin = np.minimum(cfg.limit_margin, 0.25 * (joint_limits[:, 1] - joint_limits[:, 0]))
        self.q_lo = joint_limits[:, 0] + margin
        self.q_hi = joint_limits[:, 1] - margin

        self.dq = cp.Variable(n, name="dq")
        self.J = cp.Parameter((6, n), name="J")
        self.twist = cp.Parameter(6, name="twist")
        self.q = cp.Parameter(n, name="q")
        self.q_rest = cp.Parameter(n, name="q_rest")
        self.lo = cp.Parameter(n, name="q_lo")
        self.hi = cp.Parameter(n, name="q_hi")
        self.vmax = cp.Parameter(n, nonneg=True, name="dq_max")

        w = np.array([1.0] * 3 + [cfg.orientation_weight] * 3)
        track = cp.sum_squares(cp.multiply(w, self.J @ self.dq - self.twist))
        posture = cp.sum_squares(self.dq - cfg.posture_gain * (self.q_rest - self.q))
        objective = track + cfg.damping * cp.sum_squares(self.dq) + cfg.posture_weight * posture
        q_next = self.q + cfg.dt * self.dq
        constraints = [q_next >= self.lo, q_next <= self.hi,
                       self.dq <= self.vmax, self.dq >= -self.vmax]
        self.problem = cp.Problem(cp.Minimize(objective), constraints)
        if not self.problem.is_dpp():
            raise RuntimeError("differential-IK QP is not DPP; cvxpy would recompile every step")
        self.lo.value, self.hi.value = self.q_lo, self.q_hi
        self.vmax.value = np.full(n, cfg.max_joint_velocity)
        self.q_rest.value = 0.5 * (self.q_lo + self.q_hi)
        self.solve_ms: list[float] = []

    def solve(self, J: np.ndarray, twist: np.ndarray, q: np.ndarray,
              q_rest: np.ndarray | None = None) -> np.ndarray:
        """J (6, n), twist (6,) [m/s, rad/s], q (n,) rad -> dq (n,) rad/s within the limits.

        ``q`` is clipped into the limits first so the constraints stay feasible. When OSQP does
        not reach an optimal status the step holds still (dq = 0) and a warning is logged.
        """
        self.J.value = np.asarray(J, dtype=float)
        self.twist.value = np.asarray(twist, dtype=float)
        self.q.value = np.clip(np.asarray(q, dtype=float), self.q_lo, self.q_hi)
        if q_rest is not None:
            self.q_rest.value = np.clip(np.asarray(q_rest, dtype=float), self.q_lo, self.q_hi)
        t0 = time.perf_counter()
        try:
            self.problem.solve(solver=cp.OSQP, warm_start=True, eps_abs=self.cfg.eps,
                               eps_rel=self.cfg.eps, max_iter=4000, polishing=True)
        except cp.error.SolverError as exc:
            logger.warning("differential-IK QP failed (%s); holding still this step", exc)
            return np.zeros(self.n)
        finally:
            self.solve_ms.append(1e3 * (time.perf_counter() - t0))
        if self.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self.dq.value is None:
            logger.warning("differential-IK QP status %s; holding still this step",
                           self.problem.status)
            return np.zeros(self.n)
        # OSQP meets the box only to its tolerance; clip so the limits hold exactly.
        dq = np.clip(self.dq.value, -self.vmax.value, self.vmax.value)
        q_next = np.clip(self.q.value + self.cfg.dt * dq, self.q_lo, self.q_hi)
        return (q_next - self.q.value) / self.cfg.dt


class DiffIK:
    """Pose-tracking controller for a MuJoCo site driven by ``joint_names`` (hinge/slide joints).

    model: MjModel holding the arm. site: TCP site name. joint_limits: (n, 2) rad, defaults to
    the model's joint ranges. q_rest: (n,) posture the redundancy resolves toward.
    """

    def __init__(self, model: mujoco.MjModel, joint_names: Sequence[str], site: str = "ee",
                 cfg: IKConfig | None = None, joint_limits: np.ndarray | None = None,
                 q_rest: np.ndarray | None = None) -> None:
        self.cfg = cfg or IKConfig()
        self.model = model
        self.data = mujoco.MjData(model)  # private kinematic copy; never stepped
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            sites = [model.site(i).name for i in range(model.nsite)]
            raise ValueError(f"site {site!r} not in the model; sites: {sites}")
        ids = []
        for name in joint_names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                joints = [model.joint(i).name for i in range(model.njnt)]
                raise ValueError(f"joint {name!r} not in the model; joints: {joints}")
            if int(model.jnt_type[jid]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f"joint {name!r} is not a hinge or slide joint")
            ids.append(jid)
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in ids])
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in ids])
        n = len(ids)
        if joint_limits is None:
            joint_limits = np.array([model.jnt_range[j] for j in ids], dtype=float)
        self.qp = VelocityQP(n, joint_limits, self.cfg)
        self.q_rest = None if q_rest is None else np.asarray(q_rest, dtype=float)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    @property
    def n(self) -> int:
        return self.qp.n

    def forward(self, q: np.ndarray, qpos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Site pose at joint configuration ``q`` (n,): position (3,), rotation (3, 3).

        qpos: optional full ``model.nq`` vector for the other joints (objects, fingers).
        """
        if qpos is not None:
            self.data.qpos[:] = qpos
        self.data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        return (self.data.site_xpos[self.site_id].copy(),
                self.data.site_xmat[self.site_id].reshape(3, 3).copy())

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, n) site Jacobian at ``q`` (rows: linear, angular; world frame)."""
        self.forward(q)
        mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site_id)
        return np.vstack([self._jacp[:, self.dof_adr], self._jacr[:, self.dof_adr]])

    def twist_to(self, q: np.ndarray, target_pos: np.ndarray, target_rot: np.ndarray | None,
                 max_speed: float | None = None) -> np.ndarray:
        """Desired twist (6,) from the pose at ``q`` toward the target, gains and caps applied.

        max_speed: linear speed cap [m/s] for this step, default ``cfg.max_linear_speed``.
        """
        pos, rot = self.forward(q)
        cap = self.cfg.max_linear_speed if max_speed is None else min(max_speed, self.cfg.max_linear_speed)
        v = clip_norm(self.cfg.position_gain * (np.asarray(target_pos) - pos), cap)
        w = np.zeros(3)
        if target_rot is not None:
            w = clip_norm(self.cfg.orientation_gain * rotation_error(target_rot, rot),
                          self.cfg.max_angular_speed)
        return np.concatenate([v, w])

    def step(self, q: np.ndarray, target_pos: np.ndarray,
             target_rot: np.ndarray | None = None, max_speed: float | None = None) -> np.ndarray:
        """One control period: q (n,) -> next commanded configuration (n,) toward the target.

        target_pos: (3,) world metres. target_rot: (3, 3) or None to leave orientation free
        (the angular rows are dropped). max_speed: optional linear speed cap [m/s].
        """
        q = np.clip(np.asarray(q, dtype=float), self.qp.q_lo, self.qp.q_hi)
        twist = self.twist_to(q, target_pos, target_rot, max_speed)
        mujoco.mj_jacSite(self.model, self.data, self._jacp, self._jacr, self.site_id)
        J = np.vstack([self._jacp[:, self.dof_adr], self._jacr[:, self.dof_adr]])
        if target_rot is None:
            J[3:] = 0.0  # free orientation: drop the angular rows instead of asking for no rotation
        dq = self.qp.solve(J, twist, q, self.q_rest)
        return q + self.cfg.dt * dq

    def pose_error(self, q: np.ndarray, target_pos: np.ndarray,
                   target_rot: np.ndarray | None = None) -> tuple[float, float]:
        """(position error m, orientation error rad) at ``q``."""
        pos, rot = self.forward(q)
        ang = 0.0 if target_rot is None else float(np.linalg.norm(rotation_error(target_rot, rot)))
        return float(np.linalg.norm(np.asarray(target_pos) - pos)), ang

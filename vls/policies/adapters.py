"""Action -> end-effector trajectory adapters, the ``traj (B, T, 3)`` that reward programs score.

* ``JointToEETrajectory``: joint-position targets ``(B, T, >=7)`` (gripper column ignored) ->
  the TCP position of each target configuration, by forward kinematics of the arm's URDF
  (``sim.robot.URDF_PATH``, frame ``sim.robot.EE_LINK``) through pytorch-kinematics. Batched
  over ``B * T`` configurations and differentiable with respect to the actions;
  ``trajectory_and_jacobian`` gives the per-step Jacobian for task-space guidance.
* ``EEDeltaToTrajectory``: end-effector position deltas ``(B, T, >=3)`` -> ``origin +
  cumsum(deltas)``, for policies whose actions are EE displacements.

Both implement ``vls.policies.base.ActionToTrajectory`` and take the ``device`` they run on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import Tensor


def _default_urdf() -> tuple[Path, str]:
    try:
        from sim import robot
    except ImportError as exc:  # the world package is part of this distribution
        raise ImportError(
            "JointToEETrajectory needs sim.robot.URDF_PATH; install the project (pip install -e .) "
            "or pass urdf_path= explicitly"
        ) from exc
    return Path(robot.URDF_PATH), getattr(robot, "EE_LINK", "ee")


class BatchedSerialChain:
    """Forward kinematics and the linear Jacobian of a serial chain of revolute and fixed joints
    in a few batched ops per joint: the kinematics of the pytorch-kinematics chain it is read
    from, equal to float rounding, at a fraction of its per-call op count.

    The chain is ``A_1 R_1(q_1) A_2 R_2(q_2) ... A_n R_n(q_n) · tail``: ``A_i`` the fixed offsets
    (fixed joints folded into the next offset or the tail), ``R_i`` rotations about the joint
    axes (Rodrigues, all joints at once). The Jacobian column of joint i is ``z_i × (p_ee - o_i)``
    with ``o_i, z_i`` the joint's origin and axis, in the chain's root frame.
    """

    def __init__(self, chain) -> None:
        f64 = torch.float64
        offsets, axes, pending = [], [], torch.eye(4, dtype=f64)
        for frame in chain._serial_frames:
            joint = frame.joint
            if frame.link.offset is not None and not torch.allclose(
                    frame.link.offset.get_matrix()[0].cpu().to(f64), torch.eye(4, dtype=f64)):
                raise ValueError(f"BatchedSerialChain: link {frame.name} has an offset")
            m = (torch.eye(4, dtype=f64) if joint.offset is None
                 else joint.offset.get_matrix()[0].cpu().to(f64))
            pending = pending @ m
            if joint.joint_type == "revolute":
                offsets.append(pending)
                axes.append(joint.axis.cpu().to(f64))
                pending = torch.eye(4, dtype=f64)
            elif joint.joint_type != "fixed":
                raise ValueError(f"BatchedSerialChain handles revolute and fixed joints; "
                                 f"{frame.name} is {joint.joint_type!r}")
        self.offsets = torch.stack(offsets)                      # (n, 4, 4)
        a = torch.stack(axes)                                    # (n, 3)
        k = torch.zeros(len(axes), 3, 3, dtype=f64)
        k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -a[:, 2], a[:, 1], -a[:, 0]
        k = k - k.transpose(1, 2)                                # skew-symmetric [a]x
        self.k, self.k2, self.axes, self.tail = k, k @ k, a, pending

    def to(self, dtype: torch.dtype, device: torch.device) -> BatchedSerialChain:
        for name in ("offsets", "k", "k2", "axes", "tail"):
            setattr(self, name, getattr(self, name).to(device=device, dtype=dtype))
        return self

    def _rotations(self, q: Tensor) -> Tensor:
        """``q (N, n)`` -> homogeneous joint rotations ``(N, n, 4, 4)``."""
        s, c = torch.sin(q)[..., None, None], torch.cos(q)[..., None, None]
        r = torch.eye(3, dtype=q.dtype, device=q.device) + s * self.k + (1 - c) * self.k2
        out = q.new_zeros(*q.shape, 4, 4)
        out[..., :3, :3] = r
        out[..., 3, 3] = 1.0
        return out

    def pose(self, q: Tensor) -> Tensor:
        """EE pose ``(N, 4, 4)`` of configurations ``q (N, n)``; differentiable."""
        m = self.offsets @ self._rotations(q)                    # (N, n, 4, 4)
        pose = m[:, 0]
        for i in range(1, m.shape[1]):
            pose = pose @ m[:, i]
        return pose @ self.tail

    def pose_and_jacobian(self, q: Tensor) -> tuple[Tensor, Tensor]:
        """``(EE pose (N, 4, 4), linear Jacobian ∂p_ee/∂q (N, 3, n))``."""
        rot = self._rotations(q)
        before, pose = [], None
        for i in range(q.shape[1]):
            b = self.offsets[i].expand(q.shape[0], 4, 4) if pose is None else pose @ self.offsets[i]
            before.append(b)
            pose = b @ rot[:, i]
        ee = pose @ self.tail
        frames = torch.stack(before, 1)                          # (N, n, 4, 4)
        z = (frames[..., :3, :3] @ self.axes[..., None])[..., 0]  # (N, n, 3)
        jac = torch.linalg.cross(z, ee[:, None, :3, 3] - frames[..., :3, 3], dim=-1)
        return ee, jac.transpose(1, 2)


class JointToEETrajectory:
    """``actions (B, T, D >= num_joints)`` joint targets [rad] -> EE positions ``(B, T, 3)`` [m].

    urdf_path / ee_link: the kinematic chain (default: the project's arm, ``sim.robot``).
    base_transform: ``(4, 4)`` pose of the URDF root in the world frame (default identity, i.e.
        the URDF already places the arm in the world as the MuJoCo scene does).
    dtype: float32 for steering, float64 for gradient checks.
    kinematics: "pk" = pytorch-kinematics' chain (the default, which recordings were made with);
        "batched" = ``BatchedSerialChain``, the same kinematics in fewer ops (faster per call on a
        CPU), equal to float rounding (~1e-7 m), so steered chunks differ from "pk" in the last
        bits.
    """

    def __init__(
        self, device: str | torch.device = "cpu", *, urdf_path: str | Path | None = None,
        ee_link: str | None = None, base_transform: np.ndarray | Tensor | None = None,
        dtype: torch.dtype = torch.float32, kinematics: str = "pk",
    ) -> None:
        import pytorch_kinematics as pk

        if urdf_path is None:
            default_path, default_link = _default_urdf()
            urdf_path = default_path
            ee_link = ee_link or default_link
        ee_link = ee_link or "ee"
        path = Path(urdf_path)
        if not path.exists():
            raise FileNotFoundError(f"URDF {path} does not exist")
        text = path.read_bytes()
        try:
            chain = pk.build_serial_chain_from_urdf(text, ee_link)
        except (KeyError, ValueError) as exc:
            raise ValueError(f"cannot build a chain to link {ee_link!r} from {path}: {exc}") from exc
        self.device = torch.device(device)
        self.dtype = dtype
        self.chain = chain.to(dtype=dtype, device=self.device)
        self.num_joints = len(self.chain.get_joint_parameter_names())
        self.joint_names = list(self.chain.get_joint_parameter_names())
        if base_transform is None:
            base = torch.eye(4, dtype=dtype)
        else:
            base = torch.as_tensor(np.asarray(base_transform), dtype=dtype)
            if base.shape != (4, 4):
                raise ValueError(f"base_transform must be (4, 4), got {tuple(base.shape)}")
        self.base = base.to(self.device)
        if kinematics not in ("pk", "batched"):
            raise ValueError(f"kinematics must be 'pk' or 'batched', got {kinematics!r}")
        self.kinematics = kinematics
        self.batched = (BatchedSerialChain(chain).to(dtype, self.device)
                        if kinematics == "batched" else None)

    def _configurations(self, actions: Tensor) -> tuple[int, int, Tensor]:
        """``actions (B, T, D)`` -> ``B, T`` and the joint configurations ``(B * T, num_joints)``."""
        if actions.dim() != 3 or actions.shape[-1] < self.num_joints:
            raise ValueError(
                f"actions must be (B, T, D>={self.num_joints}), got {tuple(actions.shape)}"
            )
        B, T, _ = actions.shape
        q = actions[..., : self.num_joints].reshape(B * T, self.num_joints)
        return B, T, q.to(self.device, self.dtype)

    def __call__(self, actions: Tensor) -> Tensor:
        B, T, q = self._configurations(actions)
        if self.batched is not None:
            m = self.batched.pose(q)
        else:
            m = self.chain.forward_kinematics(q).get_matrix()  # (B*T, 4, 4)
        return self._in_world(m).reshape(B, T, 3).to(actions.dtype)

    def _in_world(self, m: Tensor) -> Tensor:
        """TCP positions ``(N, 3)`` in the world frame from chain poses ``m (N, 4, 4)``."""
        return m[:, :3, 3] @ self.base[:3, :3].T + self.base[:3, 3]

    def trajectory_and_jacobian(self, actions: Tensor) -> tuple[Tensor, Tensor]:
        """The trajectory ``(B, T, 3)`` and ``∂traj[b, t] / ∂actions[b, t]`` ``(B, T, 3,
        num_joints)`` [m / rad] (the linear part of the geometric Jacobian, world frame) from
        one kinematics pass, without a graph. The EE position at step t depends on the action at
        t alone, and not on the gripper column."""
        B, T, q = self._configurations(actions)
        with torch.no_grad():
            if self.batched is not None:
                m, lin = self.batched.pose_and_jacobian(q)      # (B*T, 4, 4), (B*T, 3, n)
            else:
                jac, m = self.chain.jacobian(q, ret_eef_pose=True)  # (B*T, 6, n), (B*T, 4, 4)
                lin = jac[:, :3]
            pos, linear = self._in_world(m), self.base[:3, :3] @ lin
        return (pos.reshape(B, T, 3).to(actions.dtype),
                linear.reshape(B, T, 3, self.num_joints).to(actions.dtype))


class EEDeltaToTrajectory:
    """``actions (B, T, D >= 3)`` EE position deltas [m] -> ``origin + cumsum`` ``(B, T, 3)``.

    origin: current EE position ``(3,)`` (update it every chunk with ``set_origin``).
    scale: multiplies the deltas (e.g. a policy's metres-per-unit action scale).
    """

    def __init__(
        self, origin: np.ndarray | Tensor, device: str | torch.device = "cpu", *, scale: float = 1.0,
    ) -> None:
        self.device = torch.device(device)
        self.scale = float(scale)
        self.set_origin(origin)

    def set_origin(self, origin: np.ndarray | Tensor) -> None:
        o = torch.as_tensor(np.asarray(origin, dtype=np.float64) if not isinstance(origin, Tensor) else origin)
        if o.shape != (3,):
            raise ValueError(f"origin must be (3,), got {tuple(o.shape)}")
        self.origin = o.to(self.device)

    def __call__(self, actions: Tensor) -> Tensor:
        if actions.dim() != 3 or actions.shape[-1] < 3:
            raise ValueError(f"actions must be (B, T, D>=3), got {tuple(actions.shape)}")
        deltas = actions[..., :3] * self.scale
        return self.origin.to(deltas.dtype) + torch.cumsum(deltas, dim=1)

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


class JointToEETrajectory:
    """``actions (B, T, D >= num_joints)`` joint targets [rad] -> EE positions ``(B, T, 3)`` [m].

    urdf_path / ee_link: the kinematic chain (default: the project's arm, ``sim.robot``).
    base_transform: ``(4, 4)`` pose of the URDF root in the world frame (default identity, i.e.
        the URDF already places the arm in the world as the MuJoCo scene does).
    dtype: float32 for steering, float64 for gradient checks.
    """

    def __init__(
        self, device: str | torch.device = "cpu", *, urdf_path: str | Path | None = None,
        ee_link: str | None = None, base_transform: np.ndarray | Tensor | None = None,
        dtype: torch.dtype = torch.float32,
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
            jac, m = self.chain.jacobian(q, ret_eef_pose=True)  # (B*T, 6, n), (B*T, 4, 4)
            pos, linear = self._in_world(m), self.base[:3, :3] @ jac[:, :3]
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

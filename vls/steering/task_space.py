"""Task-space guidance: the reward gradient turned into a damped least-squares step of the arm.

A reward program scores EE positions ``p_t = f(q_t)``, so its gradient with respect to the
normalized joint targets is ``g = Jᵀ ∇_p R`` per step t, with ``J = ∂p_t / ∂x_t`` (3 × n). Arm
Jacobians are ill-conditioned: their singular values differ by 3-6×, so ``g`` points mostly
along the shoulder and elbow, and a clipped step of it overshoots along the strong direction
before the weak ones (radial reach, height) move at all. Task-space guidance uses instead

    g̃ = Jᵀ (J Jᵀ + μ I)⁻¹ ∇_p R  =  (JᵀJ + μ I)⁻¹ g        (damped least squares)

which moves the EE along ``∇_p R`` itself, at the smallest change of the normalized joints.
``(JᵀJ + μ I)⁻¹`` is positive definite, so ``g̃`` is still an ascent direction of the reward.
The damping is relative, ``μ = damping · tr(J Jᵀ) / 3`` (the mean eigenvalue of J Jᵀ), which
bounds the step near singular configurations. Terms on the actions themselves (``action_reward``,
e.g. the grasp hold on the gripper column) keep their plain gradient.

The Jacobian comes with the trajectory from one kinematics pass
(``JointToEETrajectory.trajectory_and_jacobian``), so the gradient needs autograd through the
reward program only, not through the forward kinematics.
"""

from __future__ import annotations

import torch
from torch import Tensor

from vls.policies.base import DenoisingPolicy


class TaskSpaceStep:
    """``x (B, T, D)`` normalized chunk -> ``(R (B,), g̃ (B, T, D))``: the reward (program plus
    ``action_reward``) and its task-space ascent direction with respect to ``x``, both detached;
    ``g̃`` is ``None`` when ``R`` is not a ``(B,)`` tensor. Exceptions of the reward program
    propagate (``score_particles`` reports them).

    Needs an adapter with ``trajectory_and_jacobian`` and a ``policy.unnormalize`` that is
    affine and acts element by element (the min-max normalizer is): its slope ``∂a/∂x`` is then
    one constant, taken by autograd on the first call and reused.
    """

    def __init__(
        self, policy: DenoisingPolicy, adapter, reward_fn, action_reward=None, *, damping: float,
    ) -> None:
        if not callable(getattr(adapter, "trajectory_and_jacobian", None)):
            raise ValueError(
                f"steering.precondition='task_space' needs an adapter with a per-step "
                f"trajectory_and_jacobian(actions) (e.g. JointToEETrajectory); "
                f"{type(adapter).__name__} has none: use steering.precondition='none'"
            )
        self.policy, self.adapter, self.damping = policy, adapter, damping
        self.reward_fn, self.action_reward = reward_fn, action_reward
        self._slope: Tensor | None = None

    def __call__(self, x: Tensor) -> tuple[Tensor, Tensor | None]:
        actions = self.policy.unnormalize(x.detach())
        traj, jac = self.adapter.trajectory_and_jacobian(actions)
        with torch.enable_grad():
            traj.requires_grad_(True)
            r = self.reward_fn(traj)
            if not isinstance(r, Tensor) or tuple(r.shape) != (x.shape[0],):
                return r, None
            g_p = _grad(r, traj)                                     # ∇_p R (B, T, 3)
            plain = torch.zeros_like(x)
            if self.action_reward is not None:
                xl = x.detach().requires_grad_(True)
                extra = self.action_reward(self.policy.unnormalize(xl))
                plain = _grad(extra, xl)
                r = r + extra
        slope = self.slope(x)                                        # ∂a/∂x
        n = jac.shape[-1]
        jac = jac * slope[..., None, :n]                             # (B, T, 3, n), per x
        jjt = jac @ jac.transpose(-1, -2)                            # (B, T, 3, 3)
        mu = (self.damping * jjt.diagonal(dim1=-2, dim2=-1).sum(-1) / 3).clamp_min(1e-12)
        eye = torch.eye(3, dtype=jjt.dtype, device=jjt.device)
        pull = torch.linalg.solve(jjt + mu[..., None, None] * eye, g_p[..., None])
        joints = (jac.transpose(-1, -2) @ pull)[..., 0]              # (B, T, n)
        step = plain + torch.cat([joints, torch.zeros_like(x[..., n:])], dim=-1)
        return r.detach(), step.detach()

    def slope(self, x: Tensor) -> Tensor:
        """``∂a/∂x`` of ``policy.unnormalize`` at a chunk shaped like ``x (B, T, D)``."""
        s = self._slope
        if s is None or s.shape != x.shape or s.dtype != x.dtype or s.device != x.device:
            with torch.enable_grad():
                xl = torch.zeros_like(x).requires_grad_(True)
                (s,) = torch.autograd.grad(self.policy.unnormalize(xl).sum(), xl)
            self._slope = s
        return s


def _grad(value: Tensor, wrt: Tensor) -> Tensor:
    """``∂ value.sum() / ∂ wrt``, zeros where ``value`` does not depend on ``wrt``."""
    if not value.requires_grad:
        return torch.zeros_like(wrt)
    (g,) = torch.autograd.grad(value.sum(), wrt, allow_unused=True, retain_graph=True)
    return torch.zeros_like(wrt) if g is None else g

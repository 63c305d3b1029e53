"""Task-space guidance: the damped least-squares step through the adapter's Jacobian."""

import numpy as np
import pytest
import torch

from sim import robot
from vls.policies.adapters import JointToEETrajectory
from vls.steering import SteeringConfig, steer
from vls.steering.task_space import TaskSpaceStep
from vls.steering.toy import GaussianMixturePolicy, PlanarTrajectory


class IllConditionedLinear:
    """``traj = a[..., :3] @ Aᵀ`` with singular values 1, 0.1, 0.02; column 3 is a "gripper"."""

    def __init__(self):
        q, _ = torch.linalg.qr(torch.randn(3, 3, generator=torch.Generator().manual_seed(0),
                                           dtype=torch.float64))
        self.A = q @ torch.diag(torch.tensor([1.0, 0.1, 0.02], dtype=torch.float64)) @ q.T

    def __call__(self, actions):
        return actions[..., :3] @ self.A.T.to(actions.dtype)

    def trajectory_and_jacobian(self, actions):
        return self(actions).detach(), self.A.to(actions.dtype).expand(*actions.shape[:2], 3, 3)


def _policy(dim, scale=1.0, offset=0.0):
    return GaussianMixturePolicy([[0.0] * dim], [1.0], [1.0], scale=scale, offset=offset)


def _grad(policy, x, of_actions):
    """The plain gradient ``∇_x of_actions(policy.unnormalize(x))`` ``(B, T, D)``."""
    xg = x.clone().requires_grad_(True)
    (g,) = torch.autograd.grad(of_actions(policy.unnormalize(xg)).sum(), xg)
    return g


def test_one_gauss_newton_step_lands_on_the_target_of_a_linear_adapter():
    # R = -|A a - p*|^2 with a = 2x + 1: half the preconditioned gradient is the exact step.
    pol, adapter = _policy(4, scale=2.0, offset=1.0), IllConditionedLinear()
    target = torch.tensor([0.3, -0.2, 0.1], dtype=torch.float64)
    x = torch.randn(5, 2, 4, generator=torch.Generator().manual_seed(1), dtype=torch.float64)

    def reward(traj):
        return -((traj - target) ** 2).sum(-1).sum(-1)

    g = _grad(pol, x, lambda a: reward(adapter(a)))
    r, g_task = TaskSpaceStep(pol, adapter, reward, damping=1e-12)(x)
    torch.testing.assert_close(r, reward(adapter(pol.unnormalize(x))))
    landed = adapter(pol.unnormalize(x + 0.5 * g_task))
    torch.testing.assert_close(landed, target.expand_as(landed), atol=1e-6, rtol=0)
    assert torch.all(g_task[..., 3] == 0)  # the "gripper" does not move the EE
    # The plain gradient, at its best step size, does not get there: the weak directions stall.
    best_plain = min(float(((adapter(pol.unnormalize(x + eta * g)) - target) ** 2).sum())
                     for eta in np.geomspace(1e-3, 10, 200))
    assert best_plain > 1e-3


def test_on_the_arm_the_end_effector_moves_along_the_reward_gradient():
    rng = np.random.default_rng(3)
    lo, hi = robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1]
    q = torch.as_tensor(np.concatenate([rng.uniform(lo + 0.2, hi - 0.2, (24, 7)),
                                        np.ones((24, 1))], 1)).reshape(4, 6, 8)
    pol, adapter = _policy(8), JointToEETrajectory("cpu", dtype=torch.float64)
    goal = torch.tensor([0.5, 0.1, 0.1], dtype=torch.float64)
    def reward(traj):
        return -((traj - goal) ** 2).sum(-1).sum(-1)

    g = _grad(pol, q, lambda a: reward(adapter(a)))
    _, g_task = TaskSpaceStep(pol, adapter, reward, damping=1e-4)(q)
    _, jac = adapter.trajectory_and_jacobian(q)                 # (4, 6, 3, 7)
    want = -2 * (adapter(q) - goal)                             # ∇_p R per step

    def cosine(step):
        moved = (jac @ step[..., :7, None])[..., 0]
        return torch.nn.functional.cosine_similarity(moved, want, dim=-1)

    assert cosine(g_task).min() > 0.999
    assert cosine(g).min() < 0.9, "the arm is ill-conditioned enough for this to matter"


def test_the_step_ascends_and_action_terms_keep_their_plain_gradient():
    pol, adapter = _policy(4, scale=0.5), IllConditionedLinear()
    x = torch.randn(6, 3, 4, generator=torch.Generator().manual_seed(2), dtype=torch.float64)

    def reward(traj):
        return -((traj - 0.1) ** 2).sum(-1).sum(-1)

    def action_term(a):
        return (0.3 * a[..., 3]).sum(-1)

    g_program = _grad(pol, x, lambda a: reward(adapter(a)))
    g_action = _grad(pol, x, action_term)
    r, g_task = TaskSpaceStep(pol, adapter, reward, action_term, damping=0.01)(x)
    torch.testing.assert_close(r, reward(adapter(pol.unnormalize(x))) + action_term(pol.unnormalize(x)))
    torch.testing.assert_close(g_task[..., 3], g_action[..., 3])
    assert ((g_program * (g_task - g_action)).sum(-1) > 0).all()  # ascent, per step


def test_adapters_without_a_jacobian_are_refused_with_a_clear_error():
    pol = GaussianMixturePolicy([[-0.5, 0.0], [0.5, 0.0]], [0.1, 0.1], [0.5, 0.5])
    cfg = SteeringConfig(batch_size=4, num_steps=3, precondition="task_space")
    with pytest.raises(ValueError, match="trajectory_and_jacobian"):
        steer(pol, pol.encode(), lambda tr: -tr[..., 0].sum(-1), lambda a: PlanarTrajectory()(a),
              cfg, generator=torch.Generator().manual_seed(0))
    with pytest.raises(ValueError, match="precondition_damping"):
        SteeringConfig(precondition="task_space", precondition_damping=0.0)
    with pytest.raises(ValueError, match="precondition"):
        SteeringConfig(precondition="joint_space")


@pytest.mark.parametrize("dim", [2, 4])
def test_the_toy_adapter_jacobian_matches_autograd(dim):
    a = torch.randn(2, 3, dim, generator=torch.Generator().manual_seed(dim), dtype=torch.float64)
    traj, jac = PlanarTrajectory().trajectory_and_jacobian(a)
    k = min(dim, 3)
    full = torch.autograd.functional.jacobian(PlanarTrajectory(), a)  # (2, 3, 3, 2, 3, dim)
    for b in range(2):
        for t in range(3):
            assert torch.equal(jac[b, t], full[b, t, :, b, t, :k])
    assert torch.equal(traj, PlanarTrajectory()(a))


def test_steering_in_task_space_lands_closer_than_the_plain_gradient():
    # An ill-conditioned adapter and a clipped guidance: the plain gradient spends its budget on
    # the strong direction; the task-space step moves every direction of the "EE" alike.
    pol = GaussianMixturePolicy([[0.0, 0.0, 0.0, 0.0]], [0.3], [1.0])
    adapter, goal = IllConditionedLinear(), torch.tensor([0.02, -0.01, 0.01], dtype=torch.float64)

    def reward(traj):
        return -((traj.double() - goal) ** 2).sum(-1).mean(-1).to(traj.dtype)

    misses = {}
    for precondition in ("none", "task_space"):
        cfg = SteeringConfig(batch_size=8, num_steps=10, lambda_max=1e4, guidance_clip=1.0,
                             fk=False, rbf=False, precondition=precondition, clip_x0=None,
                             clip_output=None)
        misses[precondition] = torch.tensor([
            float((adapter(steer(pol, pol.encode(), reward, adapter, cfg,
                                 generator=torch.Generator().manual_seed(seed)).chunk).double()
                   - goal).norm(dim=-1).max())
            for seed in range(5)])
    assert (misses["task_space"] < misses["none"]).all()
    assert misses["task_space"].mean() < 0.6 * misses["none"].mean()


def test_task_space_steering_of_a_zero_reward_changes_nothing():
    pol = GaussianMixturePolicy([[-0.5, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0, 0.0]], [0.1, 0.1],
                                [0.5, 0.5])
    results = [steer(pol, pol.encode(), lambda tr: tr.sum(-1).sum(-1) * 0.0,
                     IllConditionedLinear(),
                     SteeringConfig(batch_size=6, num_steps=5, precondition=precondition),
                     generator=torch.Generator().manual_seed(3))
               for precondition in ("none", "task_space")]
    torch.testing.assert_close(results[0].particles, results[1].particles)

"""Action -> EE trajectory adapters: values against MuJoCo, gradients against finite differences."""

import mujoco
import numpy as np
import pytest
import torch

from sim import robot
from vls.policies.adapters import EEDeltaToTrajectory, JointToEETrajectory


def random_joints(n, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1]
    return rng.uniform(lo + 0.1, hi - 0.1, (n, 7))


def test_joint_targets_map_to_the_mujoco_tcp():
    model = mujoco.MjModel.from_xml_path(str(robot.MJCF_PATH))
    data = mujoco.MjData(model)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "ee")
    qadr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
            for j in robot.JOINT_NAMES]
    q = random_joints(12)
    expected = []
    for row in q:
        data.qpos[qadr] = row
        mujoco.mj_kinematics(model, data)
        expected.append(data.site_xpos[site].copy())
    actions = torch.as_tensor(np.concatenate([q, np.ones((12, 1))], 1)).reshape(3, 4, 8)
    traj = JointToEETrajectory("cpu", dtype=torch.float64)(actions)
    assert traj.shape == (3, 4, 3)
    assert np.allclose(traj.reshape(12, 3).numpy(), np.asarray(expected), atol=1e-6)


def test_joint_adapter_gradient_matches_finite_differences():
    adapter = JointToEETrajectory("cpu", dtype=torch.float64)
    q = torch.as_tensor(np.concatenate([random_joints(6, 1), np.zeros((6, 1))], 1)).reshape(2, 3, 8)
    q.requires_grad_(True)
    assert torch.autograd.gradcheck(adapter, (q,), eps=1e-6, atol=1e-6)
    traj = adapter(q)
    traj.sum().backward()
    assert torch.all(q.grad[..., 7] == 0), "the gripper column does not move the TCP"


def test_joint_adapter_float32_batches_and_rejects_bad_shapes():
    adapter = JointToEETrajectory("cpu")
    a = torch.as_tensor(np.concatenate([random_joints(20 * 16, 2), np.ones((320, 1))], 1), dtype=torch.float32)
    traj = adapter(a.reshape(20, 16, 8))
    assert traj.shape == (20, 16, 3) and traj.dtype == torch.float32
    home = torch.as_tensor(np.r_[robot.HOME_QPOS, 1.0], dtype=torch.float32).view(1, 1, 8)
    assert np.allclose(adapter(home)[0, 0].numpy(), [0.45, 0.0, 0.30], atol=0.02)
    with pytest.raises(ValueError, match="D>=7"):
        adapter(torch.zeros(2, 16, 5))


def test_ee_delta_adapter_is_a_cumulative_sum_with_exact_gradient():
    origin = np.array([0.4, -0.1, 0.3])
    adapter = EEDeltaToTrajectory(origin, "cpu", scale=0.5)
    d = torch.randn(2, 5, 7, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    traj = adapter(d)
    expected = torch.as_tensor(origin) + 0.5 * torch.cumsum(d[..., :3], 1)
    assert torch.allclose(traj, expected)
    d.requires_grad_(True)
    assert torch.autograd.gradcheck(adapter, (d,), eps=1e-6, atol=1e-8)
    adapter.set_origin(torch.zeros(3, dtype=torch.float64))
    assert torch.allclose(adapter(d.detach())[:, 0], 0.5 * d.detach()[:, 0, :3])
    with pytest.raises(ValueError, match="origin must be"):
        adapter.set_origin(np.zeros(2))


def test_joint_adapter_jacobian_matches_autograd_and_its_trajectory_the_forward_pass():
    adapter = JointToEETrajectory("cpu", dtype=torch.float64)
    q = torch.as_tensor(np.concatenate([random_joints(6, 4), np.ones((6, 1))], 1)).reshape(2, 3, 8)
    traj, jac = adapter.trajectory_and_jacobian(q)
    assert traj.shape == (2, 3, 3) and jac.shape == (2, 3, 3, 7)
    torch.testing.assert_close(traj, adapter(q))
    qg = q.clone().requires_grad_(True)
    out = adapter(qg)
    rows = [torch.autograd.grad(out[..., c].sum(), qg, retain_graph=True)[0] for c in range(3)]
    torch.testing.assert_close(jac, torch.stack(rows, dim=-2)[..., :7])


def test_batched_kinematics_match_pytorch_kinematics():
    """``kinematics="batched"`` is the same chain as the pytorch-kinematics one: trajectory,
    Jacobian and gradient agree to float64 rounding."""
    pk = JointToEETrajectory(dtype=torch.float64)
    fast = JointToEETrajectory(dtype=torch.float64, kinematics="batched")
    q = 0.8 * torch.randn(3, 5, 8, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    torch.testing.assert_close(fast(q), pk(q), rtol=0, atol=1e-12)
    (p1, j1), (p2, j2) = pk.trajectory_and_jacobian(q), fast.trajectory_and_jacobian(q)
    torch.testing.assert_close(p2, p1, rtol=0, atol=1e-12)
    torch.testing.assert_close(j2, j1, rtol=0, atol=1e-12)
    a, b = q.clone().requires_grad_(True), q.clone().requires_grad_(True)
    fast(a).square().sum().backward()
    pk(b).square().sum().backward()
    torch.testing.assert_close(a.grad, b.grad, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="kinematics"):
        JointToEETrajectory(kinematics="mujoco")

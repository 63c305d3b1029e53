"""The project's Panda model: MJCF and URDF describe the same chain; joint facts are sane."""

import mujoco
import numpy as np
import pytest
import torch

from sim import robot


@pytest.fixture(scope="module")
def arm():
    model = mujoco.MjModel.from_xml_path(str(robot.MJCF_PATH))
    return model, mujoco.MjData(model)


def test_mjcf_joint_names_and_limits_match_robot_facts(arm):
    model, _ = arm
    for name, (lo, hi) in zip(robot.JOINT_NAMES, robot.JOINT_LIMITS, strict=True):
        j = model.joint(name)
        np.testing.assert_allclose(model.jnt_range[j.id], [lo, hi])
    assert model.nu == 8 and [model.actuator(i).name for i in range(8)] == list(robot.ACTUATOR_NAMES)
    assert np.all(robot.HOME_QPOS >= robot.JOINT_LIMITS[:, 0])
    assert np.all(robot.HOME_QPOS <= robot.JOINT_LIMITS[:, 1])


def test_urdf_and_mjcf_ee_positions_agree(arm):
    model, data = arm
    chain = robot.kinematic_chain(dtype=torch.float64)
    assert chain.get_joint_parameter_names() == list(robot.JOINT_NAMES)
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1], size=(64, 7))
    tf = chain.forward_kinematics(torch.tensor(q)).get_matrix().numpy()
    site = model.site(robot.EE_LINK).id
    for qi, T in zip(q, tf, strict=True):
        data.qpos[:7] = qi
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.site_xpos[site], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), T[:3, :3], atol=1e-6)


def test_home_pose_points_the_gripper_down_above_the_table(arm):
    model, data = arm
    data.qpos[:7] = robot.HOME_QPOS
    mujoco.mj_kinematics(model, data)
    site = model.site(robot.EE_LINK).id
    z_axis = data.site_xmat[site].reshape(3, 3)[:, 2]
    assert z_axis @ np.array([0, 0, -1.0]) > 0.999
    assert 0.2 < data.site_xpos[site][2] < 0.5 and 0.3 < data.site_xpos[site][0] < 0.6


def test_dh_table_reproduces_the_chain(arm):
    """Craig's modified DH with the published Panda parameters gives the flange + TCP offset."""
    model, data = arm
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]

    def mdh(a_, d_, al, th):
        ca, sa, ct, st = np.cos(al), np.sin(al), np.cos(th), np.sin(th)
        return np.array([[ct, -st, 0, a_], [st * ca, ct * ca, -sa, -d_ * sa],
                         [st * sa, ct * sa, ca, d_ * ca], [0, 0, 0, 1]])

    q = np.random.default_rng(1).uniform(robot.JOINT_LIMITS[:, 0], robot.JOINT_LIMITS[:, 1])
    T = np.eye(4)
    for i in range(7):
        T = T @ mdh(a[i], d[i], alpha[i], q[i])
    tcp = T @ np.array([0, 0, 0.107 + 0.1034, 1])
    data.qpos[:7] = q
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.site_xpos[model.site("ee").id], tcp[:3], atol=1e-9)


def test_gripper_command_maps_to_opening():
    assert robot.gripper_target(1.0) == pytest.approx(robot.FINGER_MAX_OPENING)
    assert robot.gripper_target(-3.0) == 0.0
    assert robot.gripper_opening(np.array([0.02, 0.02])) == pytest.approx(0.5)

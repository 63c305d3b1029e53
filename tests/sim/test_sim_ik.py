"""Differential-IK QP on a self-contained Panda-like kinematic chain (no dependency on sim.robot)."""

import mujoco
import numpy as np
import pytest

from sim.ik import DiffIK, IKConfig, rotation_error, top_down_rotation

# Panda kinematics (Menagerie body layout), capsule geoms only; the "ee" site sits 0.2104 m
# past the last joint like the Panda's flange + hand + fingertips.
ARM_XML = """
<mujoco model="ik_test_arm">
  <compiler angle="radian" inertiafromgeom="true"/>
  <default><joint damping="1"/><geom type="capsule" size="0.03" contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="link1" pos="0 0 0.333">
      <joint name="j1" axis="0 0 1" range="-2.8973 2.8973"/>
      <geom fromto="0 0 -0.1 0 0 0"/>
      <body name="link2" quat="1 -1 0 0">
        <joint name="j2" axis="0 0 1" range="-1.7628 1.7628"/>
        <geom fromto="0 0 0 0 -0.1 0"/>
        <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
          <joint name="j3" axis="0 0 1" range="-2.8973 2.8973"/>
          <geom fromto="0 0 0 0 0 -0.2"/>
          <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
            <joint name="j4" axis="0 0 1" range="-3.0718 -0.0698"/>
            <geom fromto="0 0 0 -0.08 0.1 0"/>
            <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
              <joint name="j5" axis="0 0 1" range="-2.8973 2.8973"/>
              <geom fromto="0 0 0 0 0 -0.2"/>
              <body name="link6" quat="1 1 0 0">
                <joint name="j6" axis="0 0 1" range="-0.0175 3.7525"/>
                <geom fromto="0 0 0 0.088 0 0"/>
                <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                  <joint name="j7" axis="0 0 1" range="-2.8973 2.8973"/>
                  <geom fromto="0 0 0 0 0 0.2"/>
                  <site name="ee" pos="0 0 0.2104"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""
JOINTS = [f"j{i}" for i in range(1, 8)]
HOME = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(ARM_XML)


def test_qp_is_dpp_and_top_down_frame(model):
    ik = DiffIK(model, JOINTS, q_rest=HOME)
    assert ik.qp.problem.is_dpp()
    r = top_down_rotation(0.4)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:, 2], [0, 0, -1])
    # rotation_error is the axis-angle taking the current frame to the desired one
    np.testing.assert_allclose(rotation_error(top_down_rotation(0.7), r), [0, 0, 0.3], atol=1e-9)


def test_converges_to_reachable_pose_within_velocity_limits(model):
    cfg = IKConfig(max_joint_velocity=0.8)
    ik = DiffIK(model, JOINTS, cfg=cfg, q_rest=HOME)
    # A pose reached by a known configuration, so it is reachable by construction.
    q_goal = HOME + np.array([0.4, 0.3, -0.2, 0.3, 0.1, -0.2, 0.5])
    target_pos, target_rot = ik.forward(q_goal)
    q = HOME.copy()
    lo, hi = ik.qp.q_lo, ik.qp.q_hi
    for _ in range(60):
        q_next = ik.step(q, target_pos, target_rot)
        assert np.all(np.abs(q_next - q) <= cfg.max_joint_velocity * cfg.dt + 1e-9)
        assert np.all(q_next >= lo - 1e-12) and np.all(q_next <= hi + 1e-12)
        q = q_next
    pos_err, rot_err = ik.pose_error(q, target_pos, target_rot)
    assert pos_err < 1e-3 and rot_err < 1e-2
    assert np.median(ik.qp.solve_ms) < 50.0  # ~2 ms on one core; loose bound for loaded CI


def test_joint_position_limits_hold_for_unreachable_target(model):
    limits = np.array([model.jnt_range[i] for i in range(7)])
    limits[[0, 2, 4]] = [-0.2, 0.2]  # the yawing joints clamped: a target to the side is out
    ik = DiffIK(model, JOINTS, joint_limits=limits, q_rest=HOME)
    q = HOME.copy()
    target = np.array([0.0, 0.6, 0.3])
    for _ in range(50):
        q = ik.step(q, target)
        assert np.all(np.abs(q[[0, 2, 4]]) <= 0.2)
    assert ik.pose_error(q, target)[0] > 0.05
    assert np.isclose(q[0], ik.qp.q_hi[0], atol=1e-6)  # pushed against its limit, not past it


def test_bad_inputs_raise_clear_errors(model):
    with pytest.raises(ValueError, match="max_joint_velocity"):
        IKConfig(max_joint_velocity=0.0)
    with pytest.raises(ValueError, match="site 'tcp'"):
        DiffIK(model, JOINTS, site="tcp")
    with pytest.raises(ValueError, match="joint 'j9'"):
        DiffIK(model, [*JOINTS[:6], "j9"])

"""The project's Franka-Panda-like arm: asset paths, joint facts and a kinematic chain.

``sim/assets/panda/panda.xml`` (MuJoCo) and ``panda.urdf`` (pytorch-kinematics) are written from
the Panda's published modified-DH parameters and joint limits; they describe the same chain, and
the URDF frame ``ee`` equals the MuJoCo site ``ee`` (TCP between the fingertips) to < 1e-6 m.

Action convention used by the env: 7 joint-position targets [rad] + one gripper command in
[0, 1] (1 open, 0 closed), mapped linearly to the finger actuator's target opening.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ASSET_DIR = Path(__file__).resolve().parent / "assets" / "panda"
MJCF_PATH = ASSET_DIR / "panda.xml"
URDF_PATH = ASSET_DIR / "panda.urdf"

JOINT_NAMES: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
FINGER_JOINT_NAMES: tuple[str, str] = ("finger_joint1", "finger_joint2")
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"actuator{i}" for i in range(1, 8)) + ("gripper",)

# Franka's published joint position limits [rad], (7, 2) rows [low, high].
JOINT_LIMITS = np.array(
    [
        [-2.8973, 2.8973],
        [-1.7628, 1.7628],
        [-2.8973, 2.8973],
        [-3.0718, -0.0698],
        [-2.8973, 2.8973],
        [-0.0175, 3.7525],
        [-2.8973, 2.8973],
    ]
)
JOINT_LIMITS.setflags(write=False)
# Franka's published joint velocity limits [rad/s], (7,).
VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
VELOCITY_LIMITS.setflags(write=False)

# Ready pose: TCP at about (0.45, 0, 0.30) m, gripper pointing straight down, fingers opening
# along world y.
HOME_QPOS = np.array([0.0, -0.2594, 0.0, -2.4315, 0.0, 2.1721, 0.7854])
HOME_QPOS.setflags(write=False)

EE_LINK = "ee"                      # URDF link == MuJoCo site
HAND_BODY = "hand"
FINGER_BODIES: tuple[str, str] = ("left_finger", "right_finger")
ROBOT_ROOT_BODY = "link0"
FINGER_MAX_OPENING = 0.04           # one finger's travel [m]; the gap is twice this
GRIPPER_OPEN, GRIPPER_CLOSED = 1.0, 0.0


def gripper_target(cmd: float) -> float:
    """Gripper command in [0, 1] (1 open) -> actuator target, one finger's opening [m]."""
    return float(np.clip(cmd, 0.0, 1.0)) * FINGER_MAX_OPENING


def gripper_opening(finger_qpos: np.ndarray) -> float:
    """Finger joint positions (2,) [m] -> opening in [0, 1] (0 closed .. 1 open)."""
    return float(np.clip(np.mean(finger_qpos) / FINGER_MAX_OPENING, 0.0, 1.0))


def kinematic_chain(device: str = "cpu", dtype=None):
    """pytorch-kinematics serial chain base -> ``ee`` built from ``panda.urdf``.

    ``chain.forward_kinematics(q (B, 7)).get_matrix() -> (B, 4, 4)`` TCP poses in the robot base
    frame, which is the world frame (the base sits at the origin).
    """
    import pytorch_kinematics as pk
    import torch

    chain = pk.build_serial_chain_from_urdf(URDF_PATH.read_bytes(), EE_LINK)
    return chain.to(dtype=dtype or torch.float32, device=device)

"""The task world: a Panda-like arm, a table and objects in MuJoCo; tasks, perturbations,
cameras and rendering. ``make_env("touch_cube", perturbation="none", seed=0)`` is the entry."""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    # headless default; must be set before mujoco is first imported to take effect
    os.environ["MUJOCO_GL"] = "egl"

from sim.camera import CameraParams  # noqa: E402
from sim.env import MAX_OBJECTS, EnvConfig, TabletopEnv, load_env_config, make_env  # noqa: E402
from sim.perturbations import PERTURBATIONS, register_perturbation  # noqa: E402
from sim.tasks import TASKS, Task, register_task  # noqa: E402

__all__ = [
    "CameraParams", "EnvConfig", "MAX_OBJECTS", "PERTURBATIONS", "TASKS", "Task", "TabletopEnv",
    "load_env_config", "make_env", "register_perturbation", "register_task",
]

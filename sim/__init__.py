"""Worlds behind one seam (``sim.world``): the project's tabletop (a Panda-like arm, a table and
objects in MuJoCo; tasks, perturbations, cameras, rendering) and benchmark adapters.

``make_world("touch_cube", perturbation="none", seed=0, instruction="touch the red cube")`` is
the entry the runner uses; ``make_env`` builds the tabletop directly.
"""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    # headless default; must be set before mujoco is first imported to take effect
    os.environ["MUJOCO_GL"] = "egl"

from sim.camera import CameraParams  # noqa: E402
from sim.env import (  # noqa: E402
    ACTION_SPACE,
    MAX_OBJECTS,
    EnvConfig,
    TabletopEnv,
    make_env,
    make_tabletop_world,
    tabletop_targets,
)
from sim.perturbations import PERTURBATIONS, register_perturbation  # noqa: E402
from sim.tasks import TASKS, Task, register_task  # noqa: E402
from sim.world import (  # noqa: E402
    WORLDS,
    ActionSpace,
    World,
    make_world,
    register_world,
    resolve_targets,
    world_for,
)

register_world("tabletop", make_tabletop_world, tasks=lambda: sorted(TASKS),
               perturbations=lambda: sorted(PERTURBATIONS), targets=tabletop_targets,
               action_space=lambda task: ACTION_SPACE, preset="tabletop")

from sim import libero as _libero  # noqa: E402  (imports no benchmark until a LIBERO task is built)

_libero.register()

__all__ = [
    "ActionSpace", "CameraParams", "EnvConfig", "MAX_OBJECTS", "PERTURBATIONS", "TASKS", "Task",
    "TabletopEnv", "WORLDS", "World", "make_env", "make_world", "register_perturbation",
    "register_task", "register_world", "resolve_targets", "world_for",
]

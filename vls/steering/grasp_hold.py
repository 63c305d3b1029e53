"""Grasp hold: a reward on the gripper channel that keeps a held object held until the goal
(and reopens the fingers for a new grasp after a miss).

Stage reward programs score the end-effector path only; as in the VLS paper, the frozen policy
decides when the fingers open and close. A multimodal policy that guidance pulls away from the
mode it was following can still open its fingers on that mode's schedule: in ``place_cube`` the
steered arm carries the cube towards the named plate while the chunk, timed for the other
plate, already releases it, and the cube drops between the plates.

While the controller sees the fingers closed on an object and the stage's normalized reward
below ``controller.release_progress`` (``StageController.keep_closed``), the runner adds, for
every particle,

    R_hold(a) = -w · mean_t max(g_t, 0)

to the stage reward, where ``g_t`` is the gripper command of step ``t`` of the chunk (the
action space's gripper channel, scaled so that 1 is open and 0 closed) and ``w = steering.grasp_hold`` is in the reward program's
units (the tabletop programs return negative squared distances in m², so ``w = 0.05`` makes a
fully opening chunk cost as much as a 22 cm miss). Guidance then pushes the gripper channel
closed like any other reward gradient, and FK resampling and best-of-B selection prefer the
particles that keep holding. Once the stage is that close to its goal the term is dropped and
the policy releases where it was trained to. The progress is read from the stage program's
reward alone (``SteeringResult.reward``): with ``R_hold`` in it, a policy that wants to release
over the goal would keep its own progress below the threshold, and the hold on.

The same channel reopens the fingers for a new grasp. When the stage decision on a gripper
trigger was to retry (a grasp that closed on nothing, an object that slipped out;
``StageController.reopen``), the runner adds

    R_open(a) = -w · mean_t max(1 - g_t, 0)

until the gripper is seen open: a frozen policy whose fingers have closed is in its carrying
mode and does not open them again by itself. This reward alone did not open them either: in a
flow place episode replayed with weights 0.05, 0.5 and 2.0, the chosen chunks' commands over
the executed steps averaged 0.02, 0.05 and 0.15 (1 = open). The runner therefore also commands
the gripper open while the grasp is retried (``RunConfig.open_on_retry``); the reward still
ranks the particles.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from torch import Tensor

ActionReward = Callable[[Tensor], Tensor]  # unnormalized actions (B, T, D) -> (B,)
GripperGoal = Literal["closed", "open"]


def grasp_hold_reward(weight: float, goal: GripperGoal = "closed", *, index: int = -1,
                      open_cmd: float = 1.0, closed_cmd: float = 0.0) -> ActionReward:
    """``actions (B, T, D)`` -> ``(B,)``, ``≤ 0``. Channel ``index`` is the gripper command, read
    as ``g = (command - closed_cmd) / (open_cmd - closed_cmd)`` (1 open, 0 closed: the tabletop's
    commands as they are; LIBERO's -1 open / 1 closed mapped onto them).

    goal "closed" (hold): commands past "open" keep their gradient (a clean estimate often
    overshoots 1 slightly); commands at or below 0 are closed and cost nothing. goal "open"
    (reopen): the mirror image, commands at or above 1 cost nothing."""
    if open_cmd == closed_cmd:
        raise ValueError(f"grasp hold needs distinct open and closed commands, got {open_cmd}")
    if weight < 0:
        raise ValueError(f"grasp hold weight must be >= 0, got {weight}")
    if goal not in ("closed", "open"):
        raise ValueError(f"grasp hold goal must be 'closed' or 'open', got {goal!r}")
    def reward(actions: Tensor) -> Tensor:
        grip = (actions[..., index] - closed_cmd) / (open_cmd - closed_cmd)
        off_goal = grip if goal == "closed" else 1.0 - grip  # > 0: short of the goal
        return -weight * off_goal.clamp(min=0.0).mean(dim=-1)

    return reward

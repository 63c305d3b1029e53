"""The world seam: the tabletop behind ``sim.make_world``, its declared action space, and the
task resolving an instruction's targets from the world's own vocabulary."""

import numpy as np
import pytest

from sim import TASKS, World, make_world, world_for
from sim.tasks import get_task, mentioned_objects


def test_tabletop_is_a_world_with_a_joint_target_action_space():
    world = make_world("place_cube", "none", seed=0)
    assert isinstance(world, World)
    space = world.action_space
    assert (space.kind, space.dim, space.num_joints, space.gripper_index) == ("joint_targets", 8, 7, 7)
    obs = world.observation()
    assert world.gripper_opening(obs) == pytest.approx(float(obs["gripper"][0]))
    np.testing.assert_array_equal(world.last_sent(), obs["qpos"].astype(np.float64))
    action = np.concatenate([obs["qpos"] + 0.05, [0.0]])
    world.step(action)
    np.testing.assert_allclose(world.last_sent(), action[:7])
    assert set(world.physics_state()) == {"qpos", "qvel", "ctrl"}
    assert not world.decided()
    world.close()


def test_tabletop_robot_base_is_measured_at_the_origin():
    from sim.world import RobotBase

    world = make_world("touch_cube", "none", seed=0)
    base = world.robot_base
    assert base == RobotBase((0.0, 0.0, 0.0), 0.0)            # link0 as the model places it
    with pytest.raises(ValueError, match="finite"):
        RobotBase((0.0, 0.0))
    world.close()


def test_action_space_limits_joint_steps_and_opens_the_gripper():
    space = make_world("touch_cube", "none", seed=0).action_space
    prev = np.zeros(7)
    a = np.array([0.3, -0.3, 0.05, 0, 0, 0, 0, 0.0])
    out = space.limit_joint_step(a, prev, 0.1)
    np.testing.assert_allclose(out, [0.1, -0.1, 0.05, 0, 0, 0, 0, 0.0])
    assert space.limit_joint_step(a, prev, 0.0) is a
    assert space.open_gripper(a)[7] == space.gripper_open == 1.0


@pytest.mark.parametrize("text, expected", [
    ("touch the red cube", ["red cube"]),
    ("press the crimson block", ["red cube"]),
    ("put the navy brick onto the emerald dish", ["blue cube", "green plate"]),
    ("stack the red cube on top of the blue cube", ["red cube", "blue cube"]),
    ("touch the cube", []),
])
def test_mentioned_objects_use_the_worlds_vocabulary(text, expected):
    assert mentioned_objects(text) == expected


def test_task_resolves_targets_and_fills_unnamed_roles():
    place = get_task("place_cube")
    assert place.targets_from_instruction("put the blue block on the blue plate") == {
        "cube": "blue cube", "plate": "blue plate"}
    assert place.targets_from_instruction("pick up the green cube") == {
        "cube": "green cube", "plate": "green plate"}
    with pytest.raises(ValueError, match="names no object"):
        get_task("touch_cube").targets_from_instruction("touch the purple sphere")


def test_make_world_judges_the_instruction_it_was_given():
    world = make_world("touch_cube", "none", seed=1, instruction="press the crimson block")
    assert world.task.targets == {"cube": "red cube"}
    explicit = make_world("touch_cube", "none", seed=1, instruction="anything",
                          targets={"cube": "blue cube"})
    assert explicit.task.targets == {"cube": "blue cube"}


def test_unknown_task_and_perturbation_name_the_choices():
    with pytest.raises(ValueError, match="choose from"):
        world_for("touch_sphere")
    with pytest.raises(ValueError, match="perturbation"):
        make_world(sorted(TASKS)[0], "earthquake", seed=0)


def test_tasks_judge_complete_behaviors_and_name_the_chosen_target():
    touch, place = get_task("touch_cube"), get_task("place_cube")
    assert touch.behavior_complete({"touched": "blue cube"})
    assert not touch.behavior_complete({"touched": None})
    assert place.behavior_complete({"grasped": "red cube", "placed_on": "blue plate"})
    assert not place.behavior_complete({"grasped": "red cube", "placed_on": None})
    assert place.chosen_target({"grasped": "red cube", "placed_on": "blue plate"}) == "red cube -> blue plate"
    assert place.chosen_target({"grasped": "red cube", "placed_on": None}) == "red cube -> (none)"
    assert touch.chosen_target({"touched": None}) is None

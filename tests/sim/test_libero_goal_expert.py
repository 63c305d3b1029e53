"""The libero_goal scripted expert: goal parsing for the ten tasks, one phase controller, and three
goals (the middle drawer, the plate push, the bottle on the rack) solved from one init state each
by the benchmark's own check.

Needs the benchmark (``make setup``): without it these tests fail with the install command. Goal
parsing reads the BDDL files only (no environment); each episode builds one world (~10-50 s on 2
cores) and is slow-marked.
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np
import pytest

from sim.libero import require_libero
from sim.libero.goal_expert import OSC_ROT_STEP, OSC_STEP, GoalExpertConfig, move_action, parse_goal

# (skill, moved object, target) the BDDL goal of each libero_goal task asks for
EXPECTED = {
    0: ("open_drawer", None, "wooden_cabinet_1_middle_region"),
    1: ("place", "akita_black_bowl_1", "flat_stove_1_cook_region"),
    2: ("place", "wine_bottle_1", "wooden_cabinet_1_top_side"),
    3: ("drawer_place", "akita_black_bowl_1", "wooden_cabinet_1_top_region"),
    4: ("place", "akita_black_bowl_1", "wooden_cabinet_1_top_side"),
    5: ("push", "plate_1", "main_table_stove_front_region"),
    6: ("place", "cream_cheese_1", "akita_black_bowl_1"),
    7: ("turn_on", None, None),
    8: ("place", "akita_black_bowl_1", "plate_1"),
    9: ("rack_place", "wine_bottle_1", "wine_rack_1_top_region"),
}


def test_goal_parsing_for_the_ten_tasks():
    benchmark = require_libero()  # not installed: an ImportError naming the install command
    from libero.libero.envs.bddl_utils import robosuite_parse_problem

    with contextlib.redirect_stdout(io.StringIO()):
        suite = benchmark.get_benchmark_dict()["libero_goal"]()
    for i, (skill, obj, target) in EXPECTED.items():
        p = robosuite_parse_problem(suite.get_task_bddl_file_path(i))
        g = parse_goal(p["goal_state"], p["objects"], p["fixtures"], p["regions"],
                       suite.get_task(i).language)
        assert (g.skill, g.obj, g.target) == (skill, obj, target), (i, suite.get_task(i).language, g)
    assert parse_goal([["Turnon", "flat_stove_1"]], {}, {"flat_stove": ["flat_stove_1"]}, {}).fixture == "flat_stove_1"
    with pytest.raises(ValueError, match="no skill"):
        parse_goal([["Stack", "a", "b"]], {}, {}, {})
    with pytest.raises(ValueError, match="one goal predicate"):
        parse_goal([["On", "a", "b"], ["On", "c", "d"]], {}, {}, {})


def test_language_push_picks_the_push_skill():
    g = parse_goal([["On", "box_1", "main_table_front_region"]], {"box": ["box_1"]},
                   {"table": ["main_table"]}, {"main_table_front_region": {"target": "main_table"}},
                   "push the box to the front")
    assert g.skill == "push"
    g = parse_goal([["On", "box_1", "main_table_front_region"]], {"box": ["box_1"]},
                   {"table": ["main_table"]}, {"main_table_front_region": {"target": "main_table"}},
                   "put the box at the front")
    assert g.skill == "place"


def test_move_action_is_a_clipped_proportional_step():
    ee = np.array([0.0, 0.0, 1.0])
    a = move_action(ee, ee + np.array([0.01, -0.5, 0.0]), np.array([0.0, 0.0, 0.1]), 1.0, speed=0.6)
    assert a.shape == (7,)
    assert a[0] == pytest.approx(0.01 / OSC_STEP)            # small errors: proportional
    assert a[1] == pytest.approx(-0.6)                        # large ones: clipped to the speed
    assert a[2] == 0.0
    assert a[5] == pytest.approx(0.1 / OSC_ROT_STEP)
    assert a[6] == 1.0
    with pytest.raises(ValueError, match="max_action"):
        GoalExpertConfig(max_action=1.5)


@pytest.mark.slow
@pytest.mark.parametrize("goal, init, skill", [(0, 0, "open_drawer"), (5, 2, "push"), (9, 0, "rack_place")])
def test_expert_reaches_the_goal(goal, init, skill):
    """The middle drawer, the plate's two-leg push, the bottle laid on the rack's sloped shelf,
    each from one official init state, judged by the benchmark's own check (push: ~40 s)."""
    require_libero()  # not installed: an ImportError naming the install command
    os.environ.setdefault("MUJOCO_GL", "egl")
    from sim.demos import record_demo
    from sim.libero import factory
    from sim.libero.goal_expert import GoalExpert

    world = factory(f"libero_goal/{goal}", "none", init)
    try:
        expert = GoalExpert(world)
        assert expert.goal.skill == skill
        demo = record_demo(world, expert, init, "goal")
        assert world.init_index == init
        assert demo.success, demo.failure
        assert world.success() and world.inner._check_success()
        assert expert.failed is None and expert.done
        assert demo.actions.shape[1] == 7 and demo.steps <= world.task.horizon
    finally:
        world.close()

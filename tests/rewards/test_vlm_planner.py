"""The mock's planner: today's two families read as before, the LIBERO vocabulary (relations,
parts, open / turn on / push, compositions), refusals that say what it understands, and the
held-out instruction set (plan level, no sandbox)."""

import dataclasses

import numpy as np
import pytest
from test_vlm_mock import KEYPOINTS, LABELS, OBJECTS, PLACE, TOUCH  # noqa: E402  (tests/rewards on sys.path)

from rewards.vlm import RewardRequest
from rewards.vlm.errors import VLMCannotAnswer
from rewards.vlm.evaluate import load_instruction_set, scene_request
from rewards.vlm.instructions import parse_instruction
from rewards.vlm.planner import UNDERSTOOD, plan
from rewards.vlm.spec import POSITIONAL


def first_and_last(spec):
    objs = [next(t["object"] for t in st["terms"] if t["type"] in POSITIONAL) for st in spec["stages"]]
    return objs[0], objs[-1]


@pytest.mark.parametrize("text", list(TOUCH) + list(PLACE))
def test_todays_families_plan_as_the_old_parser_read_them(text):
    old = parse_instruction(text, OBJECTS)
    spec, family = plan(RewardRequest(text, KEYPOINTS, LABELS, None, 16))
    assert family == old.family
    first, last = first_and_last(spec)
    assert first == old.target
    if old.family == "place":
        assert last == old.destination and [t["type"] for st in spec["stages"] for t in st["terms"]] == ["grasp", "place"]
    else:
        assert len(spec["stages"]) == 1 and spec["stages"][0]["terms"][0]["type"] == "reach"


SPATIAL = {
    "akita black bowl 1": {"centre": [0.50, 0.05, 0.93], "size": [0.12, 0.12, 0.06]},
    "akita black bowl 2": {"centre": [0.62, -0.20, 0.93], "size": [0.12, 0.12, 0.06]},
    "plate 1": {"centre": [0.50, 0.22, 0.905], "size": [0.16, 0.16, 0.01]},
    "glazed rim porcelain ramekin 1": {"centre": [0.50, -0.10, 0.92], "size": [0.08, 0.08, 0.04]},
    "cookies 1": {"centre": [0.72, -0.32, 0.92], "size": [0.10, 0.16, 0.04]},
    "wooden cabinet 1": {"centre": [0.80, 0.35, 1.05], "size": [0.25, 0.30, 0.30]},
    "flat stove 1": {"centre": [0.35, -0.35, 0.92], "size": [0.20, 0.20, 0.04]},
}


@pytest.mark.parametrize("text, bowl", [
    ("pick up the black bowl between the plate and the ramekin and place it on the plate", "akita black bowl 1"),
    ("pick up the black bowl next to the cookie box and place it on the plate", "akita black bowl 2"),
    ("put the bowl closest to the stove on the plate", "akita black bowl 2"),
    ("put the left bowl on the plate", "akita black bowl 1"),
])
def test_relations_pick_the_bowl_from_positions(text, bowl):
    spec, family = plan(scene_request(SPATIAL, text))
    assert family == "place" and first_and_last(spec) == (bowl, "plate 1")


@pytest.mark.parametrize("text", [
    "take black bowl next to ramekin and place on plate",  # LIBERO-PRO libero_spatial_lan, task 1
    "lift bowl between the plate and the ramekin and set on the plate",
    "grab the black bowl next to the ramekin and then put down onto the plate",
])
def test_a_place_clause_without_a_pronoun_moves_the_object_named_before(text):
    spec, family = plan(scene_request(SPATIAL, text))
    assert family == "place" and first_and_last(spec) == ("akita black bowl 1", "plate 1")
    assert [t["type"] for st in spec["stages"] for t in st["terms"]] == ["grasp", "place"]


def test_move_to_an_object_is_still_a_touch():
    spec, family = plan(scene_request(SPATIAL, "move to the plate"))
    assert family == "touch" and first_and_last(spec) == ("plate 1", "plate 1")


def test_open_a_drawer_grasps_its_band_and_pulls_toward_the_robot():
    spec, family = plan(scene_request(SPATIAL, "open the top drawer of the wooden cabinet"))
    assert family == "open"
    grasp, pull = spec["stages"][0]["terms"][0], spec["stages"][1]["terms"][0]
    assert grasp["type"] == "grasp" and pull["type"] == "articulate" and grasp["keypoints"] == pull["keypoints"]
    assert pull["direction"][0] < 0  # the cabinet stands at +x: its drawer comes out toward -x
    assert "grasp" in spec["stages"][0]["description"]  # the stage controller reads grasp stages by word


def test_compositions_and_push_and_turn_on():
    spec, family = plan(scene_request(SPATIAL, "open the top drawer and put the bowl next to the ramekin inside"))
    assert family == "open+place" and len(spec["stages"]) == 4
    assert spec["stages"][3]["terms"][0]["relation"] == "in"
    spec, family = plan(scene_request(SPATIAL, "push the plate to the left"))
    assert family == "push" and spec["stages"][1]["terms"][0]["direction"] == [0.0, 1.0, 0.0]
    spec, family = plan(scene_request(SPATIAL, "turn on the stove"))
    assert family == "turn_on" and [st["terms"][0]["type"] for st in spec["stages"]] == ["reach", "press"]


@pytest.mark.parametrize("text, says", [
    ("wave at the camera", "names no action"),
    ("pick up the black bowl and place it on the plate", "ambiguous"),
    ("touch the green mug", "no object in the scene matches"),
    ("put the bowl under the cabinet on the plate", "not understood"),
])
def test_refusals_list_what_the_planner_understands(text, says):
    with pytest.raises(VLMCannotAnswer, match=says) as info:
        plan(scene_request(SPATIAL, text))
    assert UNDERSTOOD in str(info.value)


def test_heldout_set_at_plan_level():
    data = load_instruction_set()
    assert len(data["items"]) >= 40
    right = 0
    for item in data["items"]:
        request = scene_request(data["scenes"][item["scene"]], item["instruction"])
        try:
            spec, _ = plan(request)
        except VLMCannotAnswer:
            right += bool(item.get("refuse"))
            continue
        first, last = first_and_last(spec)
        right += (not item.get("refuse") and first == item["object"]
                  and item.get("destination", item["object"]) == last)
    assert right / len(data["items"]) >= 0.95


def test_directions_are_the_robots_from_the_request():
    """Left, forward and "the left / front bowl" follow the request's robot base and heading;
    the default (the origin, facing +x) keeps the tabletop's plain axes exactly."""
    def push(text, **robot):
        req = dataclasses.replace(scene_request(SPATIAL, text), **robot)
        return plan(req)[0]["stages"][1]["terms"][0]["direction"]

    assert push("push the plate to the left") == [0.0, 1.0, 0.0]
    assert push("push the plate to the right") == [0.0, -1.0, 0.0]
    facing_y = {"robot_base": [0.5, -0.6, 0.9], "robot_yaw": np.pi / 2}     # the robot faces +y
    np.testing.assert_allclose(push("push the plate to the left", **facing_y), [-1, 0, 0], atol=1e-4)
    np.testing.assert_allclose(push("push the plate forward", **facing_y), [0, 1, 0], atol=1e-4)
    np.testing.assert_allclose(push("push the plate back", **facing_y), [0, -1, 0], atol=1e-4)

    def bowl(text, **robot):
        req = dataclasses.replace(scene_request(SPATIAL, text), **robot)
        return first_and_last(plan(req)[0])[0]

    # bowl 1 at (0.50, 0.05), bowl 2 at (0.62, -0.20)
    assert bowl("put the front bowl on the plate") == "akita black bowl 1"
    assert bowl("put the front bowl on the plate", robot_base=[0.62, -0.6, 0.9]) == "akita black bowl 2"
    assert bowl("put the left bowl on the plate", robot_base=[0.5, 0.9, 0.9], robot_yaw=-np.pi / 2) == "akita black bowl 2"

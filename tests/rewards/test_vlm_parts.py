"""The mock planner on a scene whose fixtures' parts are labelled (LIBERO's drawer handles and
stove knob, ``sim.libero.parts``): the ten libero_goal instructions name the right part or
object, a drawer opens along its owner -> handle direction and is grasped from the front, the
bowl goes inside the drawer (behind its handle), and the handle grasp rewards the front
approach. No LIBERO needed: the centres and extents are what perception saw in libero_goal
init state 10 (front + wrist cameras, oracle masks)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from rewards import compile_program
from rewards.vlm import RewardRequest
from rewards.vlm.evaluate import scene_keypoints
from rewards.vlm.grounding import Scene, owner_of
from rewards.vlm.planner import OPEN_DISTANCE_M, plan
from rewards.vlm.spec import APPROACH_M, POSITIONAL, compile_spec

TOP, MIDDLE = "wooden cabinet top drawer handle", "wooden cabinet middle drawer handle"
GOAL = {
    "black bowl": {"centre": [-0.075, 0.011, 0.928], "size": [0.099, 0.097, 0.042]},
    "plate": {"centre": [0.043, -0.01, 0.912], "size": [0.104, 0.117, 0.01]},
    "cream cheese": {"centre": [-0.056, 0.139, 0.915], "size": [0.079, 0.037, 0.007]},
    "wine bottle": {"centre": [-0.199, -0.057, 0.987], "size": [0.03, 0.033, 0.141]},
    "stove": {"centre": [-0.249, 0.199, 0.922], "size": [0.179, 0.183, 0.016]},
    "wine rack": {"centre": [-0.25, -0.212, 1.063], "size": [0.226, 0.163, 0.279]},
    "wooden cabinet": {"centre": [0.036, -0.245, 1.024], "size": [0.242, 0.18, 0.206]},
    "stove knob": {"centre": [-0.397, 0.199, 0.938], "size": [0.068, 0.074, 0.041]},
    TOP: {"centre": [0.047, -0.138, 1.093], "size": [0.08, 0.024, 0.009]},
    MIDDLE: {"centre": [0.042, -0.138, 1.019], "size": [0.089, 0.028, 0.01]},
    "wooden cabinet bottom drawer handle": {"centre": [0.041, -0.138, 0.952], "size": [0.087, 0.026, 0.006]},
}


def request(instruction: str) -> RewardRequest:
    kp, labels, centres = scene_keypoints(GOAL)
    return RewardRequest(instruction, kp, labels, None, 16, centres,
                         extents={n: o["size"] for n, o in GOAL.items()})


def stage_objects(spec) -> list[tuple[str, str]]:
    return [next((t["type"], t["object"]) for t in st["terms"] if t["type"] in POSITIONAL)
            for st in spec["stages"]]


@pytest.mark.parametrize("instruction, stages", [
    ("open the middle drawer of the cabinet", [("grasp", MIDDLE), ("articulate", MIDDLE)]),
    ("put the bowl on the stove", [("grasp", "black bowl"), ("place", "stove")]),
    ("put the wine bottle on top of the cabinet", [("grasp", "wine bottle"), ("place", "wooden cabinet")]),
    ("open the top drawer and put the bowl inside",
     [("grasp", TOP), ("articulate", TOP), ("grasp", "black bowl"), ("place", TOP)]),
    ("put the bowl on top of the cabinet", [("grasp", "black bowl"), ("place", "wooden cabinet")]),
    ("push the plate to the front of the stove", [("reach", "plate"), ("push", "plate")]),
    ("put the cream cheese in the bowl", [("grasp", "cream cheese"), ("place", "black bowl")]),
    ("turn on the stove", [("reach", "stove knob"), ("press", "stove knob")]),
    ("put the bowl on the plate", [("grasp", "black bowl"), ("place", "plate")]),
    ("put the wine bottle on the rack", [("grasp", "wine bottle"), ("place", "wine rack")]),
])
def test_the_ten_goal_instructions_name_the_right_part(instruction, stages):
    spec, _ = plan(request(instruction))
    assert stage_objects(spec) == stages


@pytest.mark.parametrize("instruction, stages", [
    ("open the middle layer of the drawer", [("grasp", MIDDLE), ("articulate", MIDDLE)]),
    ("open the bottom drawer of the cabinet", [("grasp", "wooden cabinet bottom drawer handle"),
                                               ("articulate", "wooden cabinet bottom drawer handle")]),
    ("open the top layer of the drawer and put the cream cheese inside",
     [("grasp", TOP), ("articulate", TOP), ("grasp", "cream cheese"), ("place", TOP)]),
    ("put the plate on the top of the drawer", [("grasp", "plate"), ("place", "wooden cabinet")]),
    ("put the wine bottle on the top of the stove", [("grasp", "wine bottle"), ("place", "stove")]),
    ("turn off the stove", [("reach", "stove knob"), ("press", "stove knob")]),
], ids=["middle_layer", "bottom_drawer", "top_layer_and_cheese", "top_of_the_drawer", "top_of_the_stove",
        "turn_off"])
def test_libero_pro_phrasings_name_the_right_part(instruction, stages):
    """LIBERO's BDDL and LIBERO-PRO's _task / _lan variants say "the middle layer of the drawer"
    for a drawer and "the top of the drawer" for the cabinet's top, not its top drawer."""
    spec, _ = plan(request(instruction))
    assert stage_objects(spec) == stages


def test_owner_of_a_part_label():
    scene = Scene(request("x"))
    assert owner_of(TOP, scene) == "wooden cabinet" and owner_of("stove knob", scene) == "stove"
    assert owner_of("wooden cabinet", scene) is None and owner_of("black bowl", scene) is None


def test_a_drawer_opens_out_through_its_handle_and_the_bowl_goes_behind_it():
    spec, family = plan(request("open the top drawer and put the bowl inside"))
    assert family == "open+place"
    grasp, pull = spec["stages"][0]["terms"][0], spec["stages"][1]["terms"][0]
    out = np.subtract(GOAL[TOP]["centre"], GOAL["wooden cabinet"]["centre"])[:2]
    out = np.r_[out / np.linalg.norm(out), 0.0]
    np.testing.assert_allclose(grasp["approach"], out, atol=1e-3)   # from the front of the face
    np.testing.assert_allclose(pull["direction"], out, atol=1e-3)   # ~ +y: toward the open side
    assert pull["distance_m"] == OPEN_DISTANCE_M
    place = spec["stages"][3]["terms"][0]
    assert place["relation"] == "in"
    depth = float(np.subtract(GOAL[TOP]["centre"], GOAL["wooden cabinet"]["centre"]) @ out)
    np.testing.assert_allclose(place["offset_m"], -out * depth, atol=1e-3)  # the drawer's middle


def test_the_handle_grasp_rewards_coming_from_the_front():
    req = request("open the middle drawer of the cabinet")
    spec, _ = plan(req)
    prog = compile_program(compile_spec(spec, req), num_keypoints=len(req.labels), horizon=16)
    kp = torch.tensor(np.asarray(req.keypoints), dtype=torch.float64)
    handle = torch.tensor(GOAL[MIDDLE]["centre"], dtype=torch.float64)
    out = torch.tensor(spec["stages"][0]["terms"][0]["approach"], dtype=torch.float64)
    stand_off = GOAL[MIDDLE]["size"][1] / 2 + APPROACH_M

    def r(p):
        return float(prog.reward(1, kp, p.expand(1, 16, 3)))

    at, front = r(handle), r(handle + stand_off * out)
    above, beside = r(handle + stand_off * torch.tensor([0.0, 0.0, 1.0])), r(handle + 0.05 * torch.tensor([1.0, 0, 0]))
    assert at == pytest.approx(0.0, abs=1e-6)                       # the grasp point itself
    assert front > above and front > beside                        # the way in is from the front


# libero_spatial/4 init state 0 as perceived (its cabinet turned; the opened top drawer hides the
# middle handle): the bowl relations still read the whole objects and the part that is named
SPATIAL_DRAWER = {
    "black bowl 1": {"centre": [0.019, -0.279, 1.157], "size": [0.102, 0.094, 0.042]},
    "black bowl 2": {"centre": [0.087, -0.131, 1.092], "size": [0.102, 0.093, 0.043]},
    "plate": {"centre": [0.047, 0.211, 0.912], "size": [0.102, 0.119, 0.01]},
    "cookie box": {"centre": [0.072, 0.041, 0.913], "size": [0.082, 0.053, 0.013]},
    "ramekin": {"centre": [-0.201, 0.19, 0.924], "size": [0.078, 0.08, 0.035]},
    "stove": {"centre": [-0.252, -0.138, 0.928], "size": [0.174, 0.18, 0.005]},
    "wooden cabinet": {"centre": [0.053, -0.214, 1.025], "size": [0.325, 0.333, 0.204]},
    "stove knob": {"centre": [-0.396, -0.14, 0.939], "size": [0.067, 0.072, 0.04]},
    TOP: {"centre": [0.147, -0.034, 1.094], "size": [0.074, 0.046, 0.007]},
    "wooden cabinet bottom drawer handle": {"centre": [0.08, -0.176, 0.948], "size": [0.085, 0.055, 0.014]},
}


@pytest.mark.parametrize("instruction, bowl", [
    ("pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate", "black bowl 2"),
    ("pick up the black bowl on the wooden cabinet and place it on the plate", "black bowl 1"),
])
def test_libero_spatial_bowl_relations_with_parts_labelled(instruction, bowl):
    kp, labels, centres = scene_keypoints(SPATIAL_DRAWER)
    spec, _ = plan(RewardRequest(instruction, kp, labels, None, 16, centres))
    assert stage_objects(spec) == [("grasp", bowl), ("place", "plate")]


def test_the_pull_rewards_the_handle_end_point_wherever_the_chunk_starts():
    """Half-way through a pull, a chunk going on to the end beats one that starts back at the
    closed position (the path reward it replaced preferred the latter)."""
    req = request("open the middle drawer of the cabinet")
    spec, _ = plan(req)
    prog = compile_program(compile_spec(spec, req), num_keypoints=len(req.labels), horizon=16)
    kp = torch.tensor(np.asarray(req.keypoints), dtype=torch.float64)
    idx = [i for i, label in enumerate(req.labels) if label == MIDDLE]
    anchor = kp[idx].mean(dim=0)
    out = torch.tensor(spec["stages"][1]["terms"][0]["direction"], dtype=torch.float64)
    s = torch.linspace(0, 1, 16, dtype=torch.float64)[:, None]
    on = anchor + out * (0.075 + 0.075 * s)                   # from half open to the end
    back = anchor + out * (0.15 * s)                          # from closed to the end
    at_end = (anchor + out * OPEN_DISTANCE_M).expand(16, 3)
    r_on, r_back, r_end = (float(prog.reward(2, kp, t[None])) for t in (on, back, at_end))
    assert r_end == pytest.approx(0.0, abs=1e-6) and r_on > r_back


LIBERO_BASE = [-0.66, 0.0, 0.912]  # libero_goal's robot0_base (LiberoWorld.robot_base, measured)


def test_the_front_of_the_stove_is_its_side_facing_the_robot():
    """libero_goal/5: the robot stands at x = -0.66, so the plate is pushed to the stove's side
    facing that base; with the robot assumed at the world origin it went to the far side."""
    def push_target(req) -> np.ndarray:
        push = plan(req)[0]["stages"][1]["terms"][0]
        assert push["type"] == "push"
        return np.asarray(GOAL["plate"]["centre"][:2]) + np.asarray(push["direction"][:2]) * push["distance_m"]

    req = request("push the plate to the front of the stove")
    stove, base = np.asarray(GOAL["stove"]["centre"][:2]), np.asarray(LIBERO_BASE[:2])
    toward = (base - stove) / np.linalg.norm(base - stove)
    here = push_target(dataclasses.replace(req, robot_base=LIBERO_BASE))
    np.testing.assert_allclose((here - stove) / np.linalg.norm(here - stove), toward, atol=1e-3)
    assert np.linalg.norm(here - base) < np.linalg.norm(stove - base)
    assert (push_target(req) - stove) @ toward < 0       # the origin's frame: the side away from it

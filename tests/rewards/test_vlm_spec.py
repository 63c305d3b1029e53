"""Typed reward specs: the published schema, validation against the scene, the compiler (every
term through the sandbox), today's two programs compiled byte for byte, the spec answer mode
and its repair."""

import json

import jsonschema
import pytest
import torch

from rewards import compile_program
from rewards.vlm import RewardGenerationFailed, RewardRequest, VLMConfig, make_vlm
from rewards.vlm.client import Query, VLMClient
from rewards.vlm.spec import (
    SCHEMA,
    SpecInvalid,
    compile_spec,
    extract_spec,
    spec_targets,
    validate_spec,
)

CENTRES = {"red cube": (0.50, -0.15, 0.02), "green cube": (0.45, 0.0, 0.02),
           "blue cube": (0.50, 0.15, 0.02), "green plate": (0.30, 0.05, 0.004)}


def fake_scene():
    kp, labels = [], []
    for name, (x, y, z) in CENTRES.items():
        if name.endswith("cube"):
            pts = [(x, y, z + 0.02), (x - 0.02, y - 0.01, z + 0.005), (x - 0.02, y + 0.01, z - 0.005)]
        else:
            pts = [(x, y, 0.008), (x + 0.04, y, 0.008), (x, y + 0.04, 0.008), (x - 0.04, y - 0.02, 0.008)]
        kp += [list(p) for p in pts]
        labels += [name] * len(pts)
    return kp, labels


KP, LABELS = fake_scene()
REQ = RewardRequest("x", KP, LABELS, None, 16, {"red cube": [0.5, -0.15, 0.02], "green plate": [0.3, 0.05, 0.004]})

# What rewards/vlm/mock.py's templates wrote before specs (commit e90d9ae), for REQ.
TOUCH_GOLDEN = '# Task breakdown:\n# Stage 1: Move the gripper to touch the red cube\n\nnum_stages = 1\n\ndef stage1_guidance(keypoints, action_sequence):\n    # pull the trajectory to the centre of the red cube\n    T = action_sequence.shape[1]\n    timesteps = torch.arange(T, device=action_sequence.device)\n    final_start = int(0.7 * T)\n    weights = torch.where(timesteps >= final_start,\n                          torch.tensor(3.0, device=action_sequence.device),\n                          torch.tensor(1.0, device=action_sequence.device))\n    weights = weights / weights.sum()\n\n    target_idx = torch.tensor([0, 1, 2], dtype=torch.long, device=keypoints.device)\n    target_pos = keypoints[target_idx].mean(dim=0)\n    dists = torch.norm(action_sequence - target_pos, dim=-1)\n    reward = -(dists ** 2 * weights).sum(dim=1)\n    return reward.mean()\n'
PLACE_GOLDEN = "# Task breakdown:\n# Stage 1: Move the gripper to grasp the red cube\n# Stage 2: Carry the red cube above the green plate and lower it onto it\n\nnum_stages = 2\n\ndef stage1_guidance(keypoints, action_sequence):\n    # grasp: over the centre of the red cube, then down to it\n    T = action_sequence.shape[1]\n    timesteps = torch.arange(T, device=action_sequence.device)\n    final_start = int(0.7 * T)\n    weights = torch.where(timesteps >= final_start,\n                          torch.tensor(3.0, device=action_sequence.device),\n                          torch.tensor(1.0, device=action_sequence.device))\n    weights = weights / weights.sum()\n\n    target_idx = torch.tensor([0, 1, 2], dtype=torch.long, device=keypoints.device)\n    grasp_pos = keypoints[target_idx].mean(dim=0) + torch.tensor([0.0133, 0.0000, -0.0067], device=keypoints.device)  # to the estimated centre\n    xy_dist = torch.norm(action_sequence[..., :2] - grasp_pos[:2], dim=-1)\n    # height target: 0.050 m above the grasp point (clear of the object's top) until the\n    # gripper is within 0.020 m of it horizontally, then down (a descent beside the object\n    # knocks it away); gated on a detached distance so the gate never pushes the gripper\n    # sideways. The horizontal error weighs 18.8x: enough that hovering over the\n    # object beats hovering at the funnel's rim, where the height target is still high.\n    over = torch.clamp(xy_dist.detach() / 0.020, max=1.0) ** 2\n    z_dist = torch.abs(action_sequence[..., 2] - (grasp_pos[2] + 0.050 * over))\n    reward = -((18.8 * xy_dist ** 2 + z_dist ** 2) * weights).sum(dim=1)\n    return reward.mean()\n\ndef stage2_guidance(keypoints, action_sequence):\n    # place: xy over the green plate, hover, then lower\n    T = action_sequence.shape[1]\n    timesteps = torch.arange(T, device=action_sequence.device)\n    final_start = int(0.6 * T)\n    weights = torch.where(timesteps >= final_start,\n                          torch.tensor(3.0, device=action_sequence.device),\n                          torch.tensor(1.0, device=action_sequence.device))\n    weights = weights / weights.sum()\n\n    dest_idx = torch.tensor([9, 10, 11, 12], dtype=torch.long, device=keypoints.device)\n    dest_center = keypoints[dest_idx].mean(dim=0) + torch.tensor([0.0000, -0.0050, -0.0040], device=keypoints.device)  # to the estimated centre\n    release_z = dest_center[2] + 0.030\n    hover_z = dest_center[2] + 0.130\n    xy_dist = torch.norm(action_sequence[..., :2] - dest_center[:2], dim=-1)\n    # height target: the hover height until the gripper is within 0.030 m of the centre\n    # horizontally, then down to the release height, flat near the centre (gated on a detached\n    # distance, as the grasp): the chunk lowers the object as soon as it is over the green plate\n    over = torch.clamp(xy_dist.detach() / 0.030, max=1.0) ** 4\n    z_target = release_z + (hover_z - release_z) * over\n    z_dist = torch.abs(action_sequence[..., 2] - z_target)\n    reward = -((xy_dist ** 2 + z_dist ** 2) * weights).sum(dim=1)\n    return reward.mean()\n"

TOUCH = {"stages": [{"description": "Move the gripper to touch the red cube",
                     "terms": [{"type": "reach", "object": "red cube"}]}]}
PLACE = {"stages": [
    {"description": "Move the gripper to grasp the red cube", "terms": [{"type": "grasp", "object": "red cube"}]},
    {"description": "Carry the red cube above the green plate and lower it onto it",
     "terms": [{"type": "place", "object": "green plate", "held": "red cube"}]}]}


def test_schema_is_a_valid_json_schema_and_ships_as_package_data():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    from importlib import resources
    assert json.loads(resources.files("rewards.vlm").joinpath("reward_spec.schema.json").read_text()) == SCHEMA


def test_todays_two_templates_compile_byte_identical():
    assert compile_spec(TOUCH, REQ) == TOUCH_GOLDEN
    assert compile_spec(PLACE, REQ) == PLACE_GOLDEN


def test_mock_code_and_spec_modes_give_the_same_program():
    for text in ("touch the red cube", "put the red cube on the green plate"):
        req = RewardRequest(text, KP, LABELS, None, 16, REQ.centres)
        code = make_vlm(VLMConfig(backend="mock")).generate_rewards(req)
        spec = make_vlm(VLMConfig(backend="mock", answer="spec")).generate_rewards(req)
        assert code.source == spec.source and code.stages == spec.stages
        assert "```json" in spec.raw and "```python" in code.raw


@pytest.mark.parametrize("spec, says", [
    ({}, "stages"),
    ({"stages": []}, "stages"),
    ({"stages": [{"description": "x", "terms": [{"type": "teleport", "object": "red cube"}]}]}, "teleport"),
    ({"stages": [{"description": "x", "terms": [{"type": "reach", "object": "purple cube"}]}]}, "labels no keypoint"),
    ({"stages": [{"description": "x", "terms": [{"type": "reach", "keypoints": [99]}]}]}, "out of range"),
    ({"stages": [{"description": "x", "terms": [{"type": "keep_closed"}]}]}, "no positional term"),
    ({"stages": [{"description": "x", "terms": [{"type": "push", "object": "red cube", "direction": [0, 0, 0]}]}]},
     "must not be zero"),
    ({"stages": [{"description": "x", "terms": [{"type": "push", "object": "red cube"}]}]}, "needs 'direction'"),
    ({"stages": [{"description": "x", "terms": [{"type": "reach", "object": "red cube", "weight": -1}]}]}, "weight"),
])
def test_invalid_specs_are_refused_with_the_reason(spec, says):
    with pytest.raises(SpecInvalid, match=says):
        validate_spec(spec, REQ)


ALL_TERMS = {"stages": [
    {"description": "reach", "terms": [{"type": "reach", "object": "red cube", "at": "centre", "offset_m": [0, 0, 0.02]}]},
    {"description": "grasp", "terms": [{"type": "grasp", "object": "red cube"}, {"type": "keep_open"}]},
    {"description": "lift", "terms": [{"type": "lift", "object": "red cube", "height_m": 0.08}, {"type": "keep_closed"}]},
    {"description": "carry", "terms": [{"type": "carry_over", "object": "green plate"}]},
    {"description": "place in", "terms": [{"type": "place", "object": "green plate", "relation": "in"}, {"type": "release"}]},
    {"description": "push", "terms": [{"type": "push", "object": "blue cube", "direction": [1, 0, 0], "distance_m": 0.1}]},
    {"description": "pull", "terms": [{"type": "articulate", "keypoints": [6, 7], "direction": [-1, 0, 0]}]},
    {"description": "press and reach", "terms": [{"type": "press", "object": "green cube", "weight": 2},
                                                 {"type": "reach", "object": "green cube", "weight": 0.5}]},
]}


def test_every_term_compiles_and_passes_the_sandbox():
    source = compile_spec(ALL_TERMS, REQ)
    prog = compile_program(source, num_keypoints=len(KP), horizon=16)
    assert prog.num_stages == 8
    kp = torch.tensor(KP, dtype=torch.float64)
    traj = (torch.rand(5, 16, 3, dtype=torch.float64) * 0.3 + torch.tensor([0.3, -0.1, 0.0])).requires_grad_()
    for s in range(1, 9):
        r = prog.reward(s, kp, traj)
        assert r.shape == (5,) and torch.isfinite(r).all()
        (g,) = torch.autograd.grad(r.sum(), traj)
        assert g.abs().sum() > 0
    assert "# gripper: keep the gripper closed" in source


def test_a_composed_stage_is_the_weighted_sum_of_its_terms():
    one = lambda t: {"stages": [{"description": "x", "terms": [t]}]}  # noqa: E731
    press = {"type": "press", "object": "green cube"}
    reach = {"type": "reach", "object": "green cube"}
    both = {"stages": [{"description": "x", "terms": [{**press, "weight": 2.0}, {**reach, "weight": 0.5}]}]}
    kp = torch.tensor(KP, dtype=torch.float64)
    traj = torch.rand(4, 16, 3, dtype=torch.float64) * 0.3
    progs = [compile_program(compile_spec(s, REQ), num_keypoints=len(KP), horizon=16) for s in (one(press), one(reach), both)]
    r_press, r_reach, r_both = (p.reward(1, kp, traj) for p in progs)
    torch.testing.assert_close(r_both, 2.0 * r_press + 0.5 * r_reach)


def test_extract_spec_reads_fenced_and_bare_json():
    assert extract_spec('Sure.\n```json\n{"stages": [1]}\n```') == {"stages": [1]}
    assert extract_spec('The plan is {"stages": []} as asked.') == {"stages": []}
    with pytest.raises(SpecInvalid, match="no JSON object"):
        extract_spec("I would touch the cube.")


def test_the_scene_schema_only_narrows_the_published_one():
    from rewards.vlm.spec import scene_schema
    narrowed = scene_schema(REQ)
    jsonschema.Draft202012Validator.check_schema(narrowed)
    jsonschema.validate(PLACE, narrowed)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"stages": [{"description": "x", "terms": [{"type": "reach", "object": "mug"}]}]}, narrowed)
    for term in ({"type": "push", "object": "red cube"}, {"type": "grasp"}):  # no direction, no object
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate({"stages": [{"description": "x", "terms": [term]}]}, narrowed)
    jsonschema.validate({"stages": [{"description": "x", "terms": [{"type": "keep_open"}]}]}, narrowed)


def test_spec_targets():
    assert spec_targets(PLACE) == {"grasp": "red cube", "place": "green plate"}


class Scripted(VLMClient):
    name = "scripted"

    def __init__(self, cfg, replies):
        super().__init__(cfg)
        self.replies, self.seen = list(replies), []

    def _complete(self, query: Query) -> str:
        self.seen.append(query)
        return self.replies.pop(0)


def test_an_invalid_spec_is_sent_back_and_repaired():
    bad = json.dumps({"stages": [{"description": "touch", "terms": [{"type": "reach", "object": "red block"}]}]})
    vlm = Scripted(VLMConfig(backend="mock", answer="spec"), [bad, json.dumps(TOUCH)])
    resp = vlm.generate_rewards(RewardRequest("touch the red cube", KP, LABELS, None, 16, REQ.centres))
    assert resp.attempts == 2 and resp.source == TOUCH_GOLDEN
    assert vlm.seen[0].response_schema[0] == "reward_spec"
    repair = vlm.seen[1].messages[-1].text
    assert "red block" in repair and "labels no keypoint" in repair and "JSON object" in repair
    assert vlm.transcript.exchanges[0].verdict.startswith("rejected (spec)")


def test_specs_that_stay_invalid_end_in_reward_generation_failed():
    vlm = Scripted(VLMConfig(backend="mock", answer="spec", max_repairs=2), ["no json here", '{"stages": 3}'])
    with pytest.raises(RewardGenerationFailed, match="try 1: spec: the reply holds no JSON object"):
        vlm.generate_rewards(RewardRequest("touch the red cube", KP, LABELS, None, 16))


def test_a_grasp_of_an_object_wider_than_the_hand_pinches_its_rim():
    """A bowl 10 cm across (perceived extent): the grasp reward is highest anywhere on the rim
    circle at the pinch height, lower at the bowl's centre; a cube keeps the centre grasp."""
    from rewards.vlm.spec import HAND_SPAN_M, RIM_INSET_M, RIM_PINCH_M

    bowl_c = [0.4, 0.3, 0.03]
    kp = KP + [[0.4, 0.35, 0.05], [0.36, 0.28, 0.05], [0.44, 0.28, 0.05]]
    labels = LABELS + ["bowl"] * 3
    req = RewardRequest("x", kp, labels, None, 16, {"bowl": bowl_c, "red cube": [0.5, -0.15, 0.02]},
                        extents={"bowl": [0.1, 0.1, 0.04], "red cube": [0.04, 0.04, 0.04]})
    grasp = lambda name: {"stages": [{"description": "x", "terms": [{"type": "grasp", "object": name}]}]}  # noqa: E731
    source = compile_spec(grasp("bowl"), req)
    assert "ring_dist" in source and 0.1 > HAND_SPAN_M
    assert "ring_dist" not in compile_spec(grasp("red cube"), req)
    prog = compile_program(source, num_keypoints=len(kp), horizon=16)
    r = 0.05 - RIM_INSET_M
    z = bowl_c[2] + 0.02 - RIM_PINCH_M
    angles = torch.linspace(0, 6.0, 5, dtype=torch.float64)
    on_rim = torch.stack([bowl_c[0] + r * torch.cos(angles), bowl_c[1] + r * torch.sin(angles),
                          torch.full_like(angles, z)], -1)[:, None].expand(5, 16, 3)
    centre = torch.tensor([bowl_c[0], bowl_c[1], z], dtype=torch.float64).expand(1, 16, 3)
    kp_t = torch.tensor(kp, dtype=torch.float64)
    rim_r, centre_r = prog.reward(1, kp_t, on_rim), prog.reward(1, kp_t, centre)
    assert torch.allclose(rim_r, torch.zeros(5, dtype=torch.float64), atol=1e-6)
    assert float(centre_r) < -1e-3


@pytest.mark.parametrize("term, shift", [
    ({"type": "reach", "object": "red cube", "at": "centre", "offset_m": [-0.05, 0.0, 0.0]}, [-0.05, 0.0, 0.0]),
    ({"type": "lift", "object": "red cube", "height_m": 0.1}, [0.0, 0.0, 0.1]),
], ids=["reach_behind_the_centre", "lift_above_the_centre"])
def test_a_term_shifted_from_an_estimated_centre_keeps_its_shift(term, shift):
    """The centre's shift ends in a comment; a further shift written after it was commented
    out, so these targets were the centre itself. The best point is the centre plus the shift."""
    source = compile_spec({"stages": [{"description": "x", "terms": [term]}]}, REQ)
    prog = compile_program(source, num_keypoints=len(KP), horizon=16)
    kp = torch.tensor(KP, dtype=torch.float64)
    target = torch.tensor(CENTRES["red cube"], dtype=torch.float64) + torch.tensor(shift, dtype=torch.float64)
    at = prog.reward(1, kp, target.expand(1, 16, 3))
    at_centre = prog.reward(1, kp, torch.tensor(CENTRES["red cube"], dtype=torch.float64).expand(1, 16, 3))
    assert float(at) == pytest.approx(0.0, abs=1e-6) and float(at_centre) < -1e-3  # 4-decimal text

"""The mock VLM: instruction families, programs through the sandbox, scene-aware rewards,
stage answers."""

import pytest
import torch

from rewards.vlm import RewardGenerationFailed, RewardRequest, StageRequest, VLMConfig, make_vlm
from rewards.vlm.instructions import parse_instruction

# A fake tabletop: three cubes (4 cm, centre 2 cm above the table at z = 0) and a thin plate.
CENTRES = {"red cube": (0.50, -0.15, 0.02), "green cube": (0.45, 0.0, 0.02),
           "blue cube": (0.50, 0.15, 0.02), "green plate": (0.30, 0.05, 0.004)}
OBJECTS = list(CENTRES)


def fake_scene() -> tuple[list[list[float]], list[str]]:
    """Keypoints on each cube's top face and front face, and on the plate's top: (13, 3)."""
    kp, labels = [], []
    for name, (x, y, z) in CENTRES.items():
        if name.endswith("cube"):
            pts = [(x, y, z + 0.02), (x - 0.02, y - 0.01, z + 0.005), (x - 0.02, y + 0.01, z - 0.005)]
        else:
            pts = [(x, y, 0.008), (x + 0.04, y, 0.008), (x, y + 0.04, 0.008), (x - 0.04, y - 0.02, 0.008)]
        kp += [list(p) for p in pts]
        labels += [name] * len(pts)
    return kp, labels


KEYPOINTS, LABELS = fake_scene()
HORIZON = 16

TOUCH = {
    "touch the red cube": "red cube",
    "Tap the red block.": "red cube",
    "reach the blue cube": "blue cube",
    "reach for the green block": "green cube",
    "poke the red cube with the gripper": "red cube",
    "please touch the blue one": "blue cube",
    "move the gripper to the red cube": "red cube",
    "go to the green cube": "green cube",
    "press on the blue block": "blue cube",
    "Touch the red cube on the left": "red cube",
}
PLACE = {
    "put the red cube on the green plate": ("red cube", "green plate"),
    "place the red block onto the plate": ("red cube", "green plate"),
    "move the blue cube to the green plate": ("blue cube", "green plate"),
    "stack the red cube on top of the blue cube": ("red cube", "blue cube"),
    "pick up the green block and put it on the plate": ("green cube", "green plate"),
    "set the blue block onto the green dish": ("blue cube", "green plate"),
    "Put the red block in the plate, please.": ("red cube", "green plate"),
    "carry the green cube over to the plate": ("green cube", "green plate"),
    "drop the blue cube onto the green plate": ("blue cube", "green plate"),
    "Take the red cube to the green plate": ("red cube", "green plate"),
}


@pytest.mark.parametrize("text, target", TOUCH.items())
def test_touch_paraphrases_parse(text, target):
    p = parse_instruction(text, OBJECTS)
    assert (p.family, p.target, p.destination) == ("touch", target, None)


@pytest.mark.parametrize("text, pair", PLACE.items())
def test_place_paraphrases_parse(text, pair):
    p = parse_instruction(text, OBJECTS)
    assert (p.family, p.target, p.destination) == ("place", *pair)


@pytest.fixture(scope="module")
def vlm():
    return make_vlm(VLMConfig(backend="mock"))


def request(text: str) -> RewardRequest:
    return RewardRequest(text, KEYPOINTS, LABELS, None, HORIZON)


@pytest.mark.parametrize("text", list(TOUCH) + list(PLACE))
def test_mock_programs_are_accepted_by_the_sandbox(vlm, text):
    resp = vlm.generate_rewards(request(text))
    family = "touch" if text in TOUCH else "place"
    assert resp.attempts == 1
    assert resp.num_stages == (1 if family == "touch" else 2) == len(resp.stages)
    assert "import" not in resp.source and "def stage1_guidance(keypoints, action_sequence)" in resp.source
    assert resp.source.rstrip().endswith("return reward.mean()")
    target = TOUCH[text] if family == "touch" else PLACE[text][0]
    assert target in resp.stages[0]
    if family == "place":
        assert "grasp" in resp.stages[0] and PLACE[text][1] in resp.stages[1]
    assert vlm.transcript.exchanges[-1].verdict == "accepted"


def line(start, end, n=HORIZON) -> torch.Tensor:
    s = torch.linspace(0, 1, n, dtype=torch.float64)[:, None]
    return torch.tensor(start, dtype=torch.float64) * (1 - s) + torch.tensor(end, dtype=torch.float64) * s


def test_touch_reward_prefers_the_named_cube(vlm):
    prog = vlm.generate_rewards(request("touch the red cube")).program
    home = (0.35, 0.0, 0.25)
    traj = torch.stack([line(home, CENTRES["red cube"]), line(home, CENTRES["blue cube"]),
                        line(home, CENTRES["green cube"])]).requires_grad_(True)
    kp = torch.tensor(KEYPOINTS, dtype=torch.float64)
    r = prog.reward(1, kp, traj)
    assert r.shape == (3,) and bool(torch.isfinite(r).all()) and bool((r <= 0).all())
    assert r[0] > r[1] and r[0] > r[2]
    r.sum().backward()
    assert torch.isfinite(traj.grad).all() and traj.grad.abs().sum() > 0
    # the program follows the keypoints it is given: swap red and blue and the preference flips
    swapped = kp.clone()
    swapped[0:3], swapped[6:9] = kp[6:9], kp[0:3]
    r2 = prog.reward(1, swapped, traj.detach())
    assert r2[1] > r2[0]


def test_place_rewards_grasp_then_lower_onto_the_plate(vlm):
    resp = vlm.generate_rewards(request("put the red cube on the green plate"))
    kp = torch.tensor(KEYPOINTS, dtype=torch.float64)
    home = (0.35, 0.0, 0.25)
    red, plate = CENTRES["red cube"], CENTRES["green plate"]
    grasp = torch.stack([line(home, red), line(home, CENTRES["blue cube"])])
    r1 = resp.program.reward(1, kp, grasp)
    assert r1[0] > r1[1]
    release = (plate[0], plate[1], 0.035)  # held cube centre: half a cube + 1 cm above the plate
    hover_then_lower = torch.cat([line(red, (plate[0], plate[1], 0.15), 9),
                                  line((plate[0], plate[1], 0.15), release, 7)])
    to_other_cube = line(red, (CENTRES["blue cube"][0], CENTRES["blue cube"][1], 0.045))
    stay_high = line(red, (plate[0], plate[1], 0.15))
    r2 = resp.program.reward(2, kp, torch.stack([hover_then_lower, to_other_cube, stay_high]))
    assert r2[0] > r2[1] and r2[0] > r2[2]
    # over the plate, the best final height is the release height: 0.008 (plate top) + half the
    # cube's visible height (0.04 - 0.008) / 2 + 1 cm clearance
    z_end = torch.linspace(0.0, 0.15, 61, dtype=torch.float64)
    traj = torch.empty(61, HORIZON, 3, dtype=torch.float64)
    traj[..., 0], traj[..., 1] = plate[0], plate[1]
    traj[:, :9, 2] = 0.15
    traj[:, 9:, 2] = z_end[:, None]
    best = z_end[resp.program.reward(2, kp, traj).argmax()].item()
    assert abs(best - (0.008 + 0.016 + 0.01)) <= 0.0026


def _keypoint_mean(kp: torch.Tensor, name: str) -> torch.Tensor:
    return kp[[i for i, lab in enumerate(LABELS) if lab == name]].mean(0)


def _still(point) -> torch.Tensor:
    return torch.tensor(point, dtype=torch.float64).expand(HORIZON, 3)


def test_grasp_and_place_aim_at_the_estimated_centres_when_the_request_has_them(vlm):
    # the fake keypoints of a cube sit on its faces; perception's centre estimates lie inside
    centres = {"red cube": [0.51, -0.14, 0.02], "green plate": [0.31, 0.04, 0.004]}
    text = "put the red cube on the green plate"
    with_centres = vlm.generate_rewards(RewardRequest(text, KEYPOINTS, LABELS, None, HORIZON, centres=centres))
    without = vlm.generate_rewards(request(text))
    assert "to the estimated centre" in with_centres.source and "estimated" not in without.source
    kp = torch.tensor(KEYPOINTS, dtype=torch.float64)
    red_mean = _keypoint_mean(kp, "red cube")
    at_centre, at_mean = _still(centres["red cube"]), red_mean.expand(HORIZON, 3)
    r = with_centres.program.reward(1, kp, torch.stack([at_centre, at_mean]))
    assert r[0].item() == pytest.approx(0.0, abs=1e-7) and r[1] < r[0]  # offsets print to 0.1 mm
    r = without.program.reward(1, kp, torch.stack([at_centre, at_mean]))
    assert r[1].item() == pytest.approx(0.0, abs=1e-12) and r[0] < r[1]
    # stage 2: over the plate's centre estimate beats over its keypoint mean (same heights)
    plate_mean = _keypoint_mean(kp, "green plate")
    traj = torch.empty(2, HORIZON, 3, dtype=torch.float64)
    traj[0, :, :2], traj[1, :, :2] = torch.tensor(centres["green plate"][:2]), plate_mean[:2]
    traj[..., 2] = 0.05
    r = with_centres.program.reward(2, kp, traj)
    assert r[0] > r[1]


def test_grasp_reward_comes_over_the_cube_before_descending(vlm):
    resp = vlm.generate_rewards(request("put the red cube on the green plate"))
    kp = torch.tensor(KEYPOINTS, dtype=torch.float64)
    red = _keypoint_mean(kp, "red cube")  # no centres: the grasp aims at the mean
    x, y, z = red.tolist()
    # both start 10 cm in front of the cube; one at its height, one 5 cm higher
    over_then_down = torch.cat([line((x - 0.10, y, z + 0.05), (x, y, z + 0.05), 9),
                                line((x, y, z + 0.05), (x, y, z), 7)])
    from_the_side = line((x - 0.10, y, z), (x, y, z))  # closer all along, but knocks the cube away
    r = resp.program.reward(1, kp, torch.stack([over_then_down, from_the_side]))
    assert r[0] > r[1]
    # beside the cube at its height: pushed up and towards it, never away
    beside = (red + torch.tensor([0.04, 0.0, 0.0], dtype=torch.float64)).expand(HORIZON, 3)[None].clone()
    beside.requires_grad_(True)
    resp.program.reward(1, kp, beside).sum().backward()
    assert (beside.grad[..., 2] > 0).all() and (beside.grad[..., 0] < 0).all()


def test_grasp_reward_has_no_optimum_at_the_funnel_rim(vlm):
    """Hovering at the approach height, closer to the cube is better all the way in, and from
    over the cube, lower is better all the way down: no ring around the cube where a steered
    approach can stall (a height target that drops inside the funnel made the rim, 2 cm out,
    score better than the point over the cube)."""
    resp = vlm.generate_rewards(request("put the red cube on the green plate"))
    kp = torch.tensor(KEYPOINTS, dtype=torch.float64)
    red = _keypoint_mean(kp, "red cube")
    hover = 0.04 + 0.03  # 3 cm above the cube's top (its top keypoint, z = 0.04)
    offsets = torch.linspace(0.0, 0.05, 26, dtype=torch.float64)
    ring = red.repeat(26, HORIZON, 1)
    ring[..., 0] += offsets[:, None]
    ring[..., 2] = hover
    r = resp.program.reward(1, kp, ring)
    assert (r[1:] < r[:-1]).all()
    heights = torch.linspace(hover, red[2].item(), 26, dtype=torch.float64)
    down = red.repeat(26, HORIZON, 1)
    down[..., 2] = heights[:, None]
    r = resp.program.reward(1, kp, down)
    assert (r[1:] > r[:-1]).all()


def test_mock_is_deterministic(vlm):
    a = vlm.generate_rewards(request("stack the red cube on top of the blue cube"))
    b = make_vlm(VLMConfig()).generate_rewards(request("stack the red cube on top of the blue cube"))
    assert a.source == b.source and a.raw == b.raw


@pytest.mark.parametrize("text, says", [
    ("open the drawer", "cannot tell whose drawer"),
    ("sing a song", "names no action it knows"),
    ("touch the purple cube", "no object in the scene matches 'purple cube'"),
    ("touch the green one", "ambiguous"),
    ("put the red cube", "not where"),
    ("put the red cube on the red cube", "on itself"),
])
def test_unsupported_instructions_fail_clearly(text, says):
    vlm = make_vlm(VLMConfig())
    with pytest.raises(RewardGenerationFailed, match=says) as info:
        vlm.generate_rewards(request(text))
    assert text in str(info.value)
    assert "the mock VLM plans: touch X" in str(info.value)  # what it understands
    assert vlm.transcript.exchanges == []  # nothing was answered


def stage(trigger, current, stages=("Move the gripper to grasp the red cube", "Carry the red cube onto the plate"),
          closed=None, reward=0.5, opening=None, held=None):
    return StageRequest("put the red cube on the green plate", list(stages), current, trigger, reward,
                        gripper_closed=closed, gripper_opening=opening, held_opening=held)


@pytest.mark.parametrize("req, expected", [
    (stage("reward_low", 1, reward=0.2), ("reinforce", 1, True, False)),
    (stage("reward_low", 2, reward=0.1), ("reinforce", 2, True, False)),
    (stage("reward_high", 1, reward=0.9), ("maintain", 1, False, False)),  # policy finishes the grasp
    (stage("gripper", 1, closed=True), ("advance", 2, True, False)),
    (stage("gripper", 1, closed=True, opening=0.48), ("advance", 2, True, False)),  # holds the cube
    (stage("gripper", 1, closed=True, opening=0.02), ("reinforce", 1, True, False)),  # closed on nothing
    (stage("gripper", 1, closed=True, opening=0.02, held=0.0), ("advance", 2, True, False)),  # a thin rim
    (stage("gripper", 1, closed=True, opening=0.3, held=0.4), ("reinforce", 1, True, False)),
    (stage("reward_high", 1, closed=True, opening=0.02, reward=0.9), ("maintain", 1, True, False)),
    (stage("reward_high", 1, closed=False, opening=1.0, reward=0.9), ("maintain", 1, False, False)),
    (stage("gripper", 1, closed=False), ("maintain", 1, True, False)),
    (stage("gripper", 2, closed=False, reward=0.9), ("maintain", 2, False, True)),  # released on the plate: done
    (stage("gripper", 2, closed=False, reward=0.3), ("maintain", 2, False, True)),  # a release ends the task
    (stage("gripper", 2, closed=False, reward=None), ("maintain", 2, False, True)),
    (stage("reward_high", 2, reward=0.95), ("maintain", 2, False, False)),
    (stage("reward_high", 1, stages=("move above the plate", "lower onto it")), ("advance", 2, True, False)),
    (stage("reward_high", 1, stages=("touch the red cube",)), ("maintain", 1, False, False)),
    (stage("gripper", 1, stages=("touch the red cube",)), ("maintain", 1, True, False)),
    (stage("object_lost", 2, closed=True, opening=0.01), ("reinforce", 1, True, False)),  # grasp again
    (stage("object_lost", 3, closed=True, opening=0.01,  # back to the latest grasp stage
           stages=("grasp the red cube", "grasp the blue cube", "stack them")), ("reinforce", 2, True, False)),
    (stage("object_lost", 2, closed=True, opening=0.01, stages=("lift", "carry")), ("reinforce", 2, True, False)),
])
def test_mock_stage_answers(vlm, req, expected):
    d = vlm.stage_query(req)
    assert (d.action, d.stage, d.guidance_on, d.done) == expected
    assert d.evidence and d.raw.startswith("stage ")
    assert vlm.transcript.exchanges[-1].kind == "stage"

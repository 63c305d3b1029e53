"""Reply parsing and prompt rendering: code extraction, stage comments, stage decisions."""

import numpy as np
import pytest

from rewards.vlm import (
    NoCodeFound,
    RewardRequest,
    StageReplyUnreadable,
    StageRequest,
    extract_code,
    parse_stage_decision,
    parse_stage_descriptions,
    render_reward_prompt,
    render_stage_prompt,
)
from rewards.vlm.prompting import keypoint_object_map, render_repair, render_template

PROGRAM = """# Task breakdown:
# Stage 1: Move gripper to the red cube
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    target = keypoints[0]
    reward = -(torch.norm(action_sequence - target, dim=-1) ** 2).sum(dim=1)
    return reward.mean()
"""


def fenced(code: str, lang: str = "python") -> str:
    return f"```{lang}\n{code}```"


# ---- code extraction ----------------------------------------------------------------------

def test_extracts_single_python_block_with_prose_around():
    reply = "Sure! Here is the program.\n\n" + fenced(PROGRAM) + "\n\nIt pulls the gripper to the cube."
    assert extract_code(reply) == PROGRAM


def test_prefers_block_with_stage_functions_over_longer_example():
    example = "x = 1\n" * 40  # a longer python block without stage functions
    reply = fenced(example) + "\nThe program:\n" + fenced(PROGRAM)
    assert extract_code(reply) == PROGRAM


def test_takes_longest_of_several_full_programs():
    short = "num_stages = 1\ndef stage1_guidance(keypoints, action_sequence):\n    return 0\n"
    reply = fenced(short) + "\nbetter:\n" + fenced(PROGRAM)
    assert extract_code(reply) == PROGRAM


def test_python_tag_beats_untagged_block():
    other = PROGRAM.replace("keypoints[0]", "keypoints[1]")
    reply = fenced(other, "") + "\n" + fenced(PROGRAM, "py")
    assert extract_code(reply) == PROGRAM


def test_joins_program_split_over_blocks():
    head = "num_stages = 2\n"
    s1 = "def stage1_guidance(keypoints, action_sequence):\n    return action_sequence.sum()\n"
    s2 = "def stage2_guidance(keypoints, action_sequence):\n    return action_sequence.mean()\n"
    reply = fenced(head) + "\nstage one:\n" + fenced(s1) + "\nstage two:\n" + fenced(s2)
    code = extract_code(reply)
    assert code.index("num_stages") < code.index("stage1_guidance") < code.index("stage2_guidance")


def test_unclosed_fence_runs_to_end_of_reply():
    assert extract_code("```python\n" + PROGRAM) == PROGRAM


def test_crlf_and_tilde_fences():
    reply = ("~~~python\n" + PROGRAM + "~~~\n").replace("\n", "\r\n")
    assert extract_code(reply) == PROGRAM


def test_bare_code_without_fences_trims_prose():
    reply = "Here you go:\n" + PROGRAM + "\nThis reward is negative and reaches 0 at the cube."
    code = extract_code(reply)
    assert code == PROGRAM


def test_lone_import_torch_becomes_comment_keeping_line_numbers():
    src = "import torch\n" + PROGRAM
    code = extract_code(fenced(src))
    assert "import torch" not in code.replace("# import torch removed", "")
    assert code.count("\n") == src.count("\n")
    # an aliased or other import is left for the sandbox to reject
    assert "import numpy as np" in extract_code(fenced("import numpy as np\n" + PROGRAM))


@pytest.mark.parametrize("reply", ["", "I cannot help with that.", fenced("print('hi')\n"),
                                   "```\n```", None])
def test_no_code_raises(reply):
    with pytest.raises(NoCodeFound, match="no ```python code block"):
        extract_code(reply)


# ---- stage descriptions -------------------------------------------------------------------

def test_stage_descriptions_from_comments():
    src = ("# Task breakdown:\n# Stage 1: [Move gripper to grasp red cube]\n"
           "#   stage 2 - carry it to the green plate\n### stage 1 guidance\nnum_stages = 2\n")
    assert parse_stage_descriptions(src, 2) == ["Move gripper to grasp red cube",
                                                "carry it to the green plate"]


def test_missing_stage_comment_gets_a_plain_name():
    assert parse_stage_descriptions("# Stage 2: place it\n", 2) == ["stage 1", "place it"]


# ---- stage decisions ----------------------------------------------------------------------

def test_stage_decision_advance_with_evidence():
    d = parse_stage_decision("stage 2\nguidance: yes\nevidence: grasped the cube", 1, 2, "gripper")
    assert (d.action, d.stage, d.guidance_on, d.done) == ("advance", 2, True, False)
    assert d.evidence == "grasped the cube"


def test_stage_decision_markdown_and_fence_tolerated():
    reply = "```\n**Stage:** 1\n**Guidance:** no\nDecision: maintain\n```"
    d = parse_stage_decision(reply, 1, 2, "reward_high")
    assert (d.action, d.stage, d.guidance_on) == ("maintain", 1, False)


def test_stage_decision_same_stage_low_reward_is_reinforce():
    d = parse_stage_decision("stage 1\nguidance: yes", 1, 2, "reward_low")
    assert d.action == "reinforce"
    assert parse_stage_decision("stage 2\nguidance: yes", 2, 2, "object_lost").action == "reinforce"
    d = parse_stage_decision("stage 1\nguidance: yes\ndecision: reinforce", 1, 2, "reward_high")
    assert d.action == "reinforce"
    # going back to an earlier stage (object dropped) is a reinforce of that stage
    d = parse_stage_decision("stage 1\nguidance: yes", 2, 2, "gripper")
    assert (d.action, d.stage) == ("reinforce", 1)


def test_stage_zero_means_done_guidance_off():
    d = parse_stage_decision("stage 0\nguidance: yes", 2, 2, "gripper")
    assert d.done and not d.guidance_on and d.stage == 2 and d.action == "maintain"


@pytest.mark.parametrize("reply, why", [
    ("guidance: yes", "no 'stage N'"),
    ("stage 1", "no 'guidance"),
    ("stage 3\nguidance: no", "stage 3 does not exist"),
])
def test_unreadable_stage_replies(reply, why):
    with pytest.raises(StageReplyUnreadable, match=why):
        parse_stage_decision(reply, 1, 2, "reward_high")


# ---- prompt rendering ---------------------------------------------------------------------

LABELS = ["red cube", "red cube", "green plate"]
KEYPOINTS = [[0.5, -0.1, 0.04], [0.52, -0.1, 0.03], [0.3, 0.2, 0.008]]


def test_reward_prompt_holds_the_query_facts_and_no_placeholders():
    image = np.zeros((24, 32, 3), np.uint8)
    text = render_reward_prompt(RewardRequest("Touch the {red} cube", KEYPOINTS, LABELS, image, 16),
                                ["tabletop"])
    assert 'Instruction: "Touch the {red} cube"' in text  # values are inserted verbatim
    assert "- red cube: 0, 1" in text and "- green plate: 2" in text
    assert "- 2: [0.300, 0.200, 0.008] (green plate)" in text
    assert "Trajectory length T: 16" in text and "Number of keypoints K: 3" in text
    assert "Tabletop scene" in text  # task pattern snippet
    assert "annotated image of the scene follows" in text
    for rule in ("torch.where", "reward.mean()", "dtype=torch.long", "import torch", "stageN_guidance"):
        assert rule in text
    without = render_reward_prompt(RewardRequest("touch", KEYPOINTS, LABELS, None, 16), [])
    assert "No image is attached" in without and "no task-specific patterns" in without
    assert "(not estimated: use the mean of an object's keypoints)" in without
    with_centres = render_reward_prompt(
        RewardRequest("touch", KEYPOINTS, LABELS, None, 16, centres={"red cube": [0.5, -0.1, 0.02]}), [])
    assert "- red cube: [0.500, -0.100, 0.020]" in with_centres and "not estimated" not in with_centres


def test_prompts_state_where_the_robot_stands_and_faces():
    from rewards.vlm.prompting import render_spec_prompt

    origin = RewardRequest("touch", KEYPOINTS, LABELS, None, 16)
    assert origin.robot_base == [0.0, 0.0, 0.0] and origin.robot_yaw == 0.0  # the default: the tabletop's
    libero = RewardRequest("touch", KEYPOINTS, LABELS, None, 16, robot_base=[-0.66, 0.0, 0.912])
    for text in (render_reward_prompt(libero, []), render_spec_prompt(libero)):
        assert ("Robot: base at [-0.660, 0.000, 0.912], facing [1.00, 0.00, 0.00] (its forward); "
                "its left is [0.00, 1.00, 0.00]") in text
    assert "Robot: base at [0.000, 0.000, 0.000]" in render_spec_prompt(origin)
    for bad in ({"robot_base": [0.0, 0.0]}, {"robot_base": [0.0, float("nan"), 0.0]}, {"robot_yaw": float("inf")}):
        with pytest.raises(ValueError, match="robot_"):
            RewardRequest("touch", KEYPOINTS, LABELS, None, 16, **bad)


def test_stage_prompt_trigger_words_and_images():
    req = StageRequest("put the red cube on the plate", ["grasp the red cube", "place it"], 1,
                       "gripper", 0.4, gripper_closed=True, gripper_opening=0.02, labels=LABELS,
                       initial_image=np.zeros((8, 8, 3), np.uint8), current_image=np.zeros((8, 8, 3), np.uint8))
    text = render_stage_prompt(req)
    assert "Trigger: gripper closed" in text
    assert "- Stage 1: grasp the red cube" in text and "- Stage 2: place it" in text
    assert "stage 1 of 2" in text and "0.40" in text and "Two images follow" in text
    assert "Gripper: closed, finger opening 0.02" in text
    req_low = StageRequest("x", ["a"], 1, "reward_low", 0.1)
    text = render_stage_prompt(req_low)
    assert "reward fell below the lower threshold (normalized reward 0.10)" in text
    assert "Gripper: unknown" in text
    assert "No images are attached" in text and "(not given)" in text
    lost = render_stage_prompt(StageRequest("x", ["grasp a", "carry a"], 2, "object_lost",
                                            gripper_closed=True, gripper_opening=0.01))
    assert "Trigger: object lost: the closed fingers came together" in lost
    assert '- "object lost": the gripper stayed closed' in lost
    with pytest.raises(ValueError, match="gripper_opening must lie in"):
        StageRequest("x", ["a"], 1, "gripper", gripper_closed=True, gripper_opening=1.5)


def test_render_template_is_strict_and_never_evaluates():
    assert render_template("a {x} {{literal}}", {"x": "{y.__class__}"}) == "a {y.__class__} {literal}"
    with pytest.raises(ValueError, match="placeholder {y} has no value"):
        render_template("{y}", {})
    with pytest.raises(ValueError, match="no placeholder"):
        render_template("plain", {"x": "1"})
    with pytest.raises(ValueError, match="stray"):
        render_template("a { b", {})
    with pytest.raises(ValueError, match="stray"):  # no attribute access through placeholders
        render_template("{x.__class__}", {"x": "1"})


def test_repair_message_names_reason_line_and_tries():
    text = render_repair("forbidden", "name 'open' is not allowed", 4, 9, 1)
    assert "(forbidden) at line 4, column 9: name 'open' is not allowed" in text
    assert "Tries left after this one: 1" in text
    # the sandbox's messages already start with the place: not repeated
    text = render_repair("syntax", "line 2, column 1: invalid syntax", 2, 1, 0, detail="Trace: x")
    assert "(syntax): line 2, column 1" in text and "Trace: x" in text


def test_keypoint_map_groups_in_first_seen_order():
    assert keypoint_object_map(["b", "a", "b"]) == "- b: 0, 2\n- a: 1"

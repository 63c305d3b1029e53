"""``mock``: a deterministic, offline stand-in for a VLM that plans reward specs.

It plans the instruction against the request's keypoint labels, keypoints and centre estimates
(``planner.plan``: touch, pick and place, pick, open / close, turn on / off, push, and two of
them joined; objects named by words and relations) into a typed reward spec
(``rewards.vlm.spec``), and answers as the configuration asks (``vlm.answer``):

- ``code``: the spec compiled into program source (``spec.compile_spec``) in a ```python block,
  the paper's format; for today's two tabletop families the source is the text the mock's
  templates wrote before specs, character for character;
- ``spec``: the spec itself in a ```json block, which the client validates and compiles.

Either way the reply goes through the same extraction and sandbox as any model's. An
instruction it cannot plan raises ``VLMCannotAnswer`` listing what it understands.

The two tabletop programs, as compiled from their specs:

- touch X: 1 stage; minus the time-weighted squared distance of the trajectory to the centre of
  X's keypoints (a point on its seen surface, where a touch lands), the last 30% of the points
  weighted 3x.
- place X on Y: stage 1 (grasp) pulls the xy position to X's estimated centre
  (``request.centres``, written as an offset from its keypoints' mean, so the fingers close
  around X, not on the face its keypoints sit on) and the height to 3 cm above X's top while
  the gripper is more than 2 cm away horizontally, falling quadratically to the centre as it
  comes over X (a descent beside X knocks it away). The horizontal error weighs more than the
  height error (``funnel_xy_weight``): with equal weights, hovering at the funnel's rim, where
  the height target is still high, scored better than hovering over X, and steering stalled
  there, 2-3 cm from X. Stage 2 pulls the xy position to Y's estimated centre at every point
  and the height to a hover point 10 cm above the release height while the gripper is more
  than 3 cm from Y's centre horizontally, falling (quartically, flat near the centre) to the
  release height as it comes over Y: Y's highest keypoint plus half of X's height (X's highest
  keypoint above the lowest keypoint of the scene, which stands in for the table), plus 1 cm.
  The descent is gated by place, not by time: a chunk is executed only up to its middle
  (``action_steps`` of ``horizon``), and with "hover, then (last 40% of the chunk) lower" every
  executed half-chunk hovered, so the arm hovered over Y until the grasp hold let the cube drop.

Stage queries are answered from the request: ``reward_low`` -> reinforce the stage;
``reward_high`` on a grasp stage -> keep it with guidance off (the policy closes the gripper);
``reward_high`` elsewhere -> advance if a next stage exists, else guidance off;
gripper closed on a grasp stage -> advance, unless the measured finger opening is below the
request's ``held_opening`` (default ``EMPTY_GRIP_OPENING``; the fingers met each other, not the
object: the grasp missed) -> stay on
the stage and keep steering; ``object_lost`` (the closed fingers came together on a later
stage) -> reinforce the latest grasp stage; in both cases the controller then opens the gripper
for a new grasp. Gripper opened on the last (placing) stage -> done, guidance off.
The mock cannot see where the object landed, and its keypoints come from the first frame: a
new grasp is steered to where the object first stood, which is right for a grasp that closed
beside it and wrong for an object thrown away. An early release is prevented upstream (the
controller's grasp hold, ``vls.steering.grasp_hold``); sending the arm back to the object's
first position after a release on the plate would sweep it off again.
"""

from __future__ import annotations

import json
import re

from rewards.vlm.client import Query, VLMClient
from rewards.vlm.planner import plan
from rewards.vlm.registry import register_backend
from rewards.vlm.schema import StageRequest
from rewards.vlm.spec import (  # noqa: F401  (re-exported: the mock's constants live with the compiler)
    APPROACH_M,
    CLEARANCE_M,
    FUNNEL_M,
    HOVER_M,
    PLACE_FUNNEL_M,
    compile_spec,
    funnel_xy_weight,
)

# Closed fingers read ~0.48 around a 4 cm cube and ~0 around nothing (sim.robot.gripper_opening).
EMPTY_GRIP_OPENING = 0.25


_GRASP_WORDS = re.compile(r"\b(grasp|grab|pick|seize)\b", re.I)


def decide_stage(request: StageRequest) -> tuple[int, bool, str, str]:
    """(stage to answer, 0 = done; guidance on; decision word; evidence) for a stage query."""
    s, n = request.current_stage, request.num_stages
    grasp = bool(_GRASP_WORDS.search(request.stages[s - 1]))
    has_next = s < n
    held = EMPTY_GRIP_OPENING if request.held_opening is None else request.held_opening
    missed = (grasp and bool(request.gripper_closed) and request.gripper_opening is not None
              and request.gripper_opening < held)
    if request.trigger == "reward_low":
        return s, True, "reinforce", f"the reward of stage {s} dropped; steer toward its target again"
    if request.trigger == "object_lost":
        back = max((i for i in range(1, s + 1) if _GRASP_WORDS.search(request.stages[i - 1])), default=s)
        return back, True, "reinforce", f"the fingers shut on nothing; grasp the object again (stage {back})"
    if request.trigger == "reward_high":
        if missed:
            return s, True, "maintain", "the fingers are shut on nothing; keep steering to the object"
        if grasp and has_next:
            return s, False, "maintain", "the gripper is at the object; the policy finishes the grasp"
        if has_next:
            return s + 1, True, "advance", f"stage {s} reached its target; stage {s + 1} is next"
        return s, False, "maintain", "the last stage is near its target; no more steering needed"
    if request.gripper_closed is None:
        return s, True, "maintain", "the gripper changed state; keep the current stage"
    if request.gripper_closed:
        if missed:
            return s, True, "reinforce", "the fingers closed on nothing; the grasp missed, steer back to the object"
        if grasp and has_next:
            return s + 1, True, "advance", "the gripper closed on the object; carry it to the next target"
        return s, True, "maintain", "the gripper closed; keep the current stage"
    if not has_next and not grasp:
        return 0, False, "maintain", "the gripper let the object go on the last stage; the task is over"
    return s, True, "maintain", "the gripper opened before the stage was done; keep steering"


@register_backend("mock")
class MockVLM(VLMClient):
    """Deterministic offline backend; see the module docstring."""

    name = "mock"
    default_model = "mock-v1"

    def _complete(self, query: Query) -> str:
        request = query.request
        if isinstance(request, StageRequest):
            stage, guidance, decision, evidence = decide_stage(request)
            return (f"stage {stage}\nguidance: {'yes' if guidance else 'no'}\n"
                    f"decision: {decision}\nevidence: {evidence}\n")
        spec, family = plan(request)
        if self.cfg.answer == "spec":
            lead = ("Here is the spec again; I do not see a different way to write it."
                    if query.kind == "repair" else
                    f"The instruction is a {family} task; the reward spec follows.")
            return f"{lead}\n\n```json\n{json.dumps(spec, indent=1)}\n```\n"
        source = compile_spec(spec, request)
        lead = ("Here is the program again; I do not see a different way to write it."
                if query.kind == "repair" else
                f"The instruction is a {family} task; the program follows.")
        return f"{lead}\n\n```python\n{source}```\n"

"""``mock``: a deterministic, offline stand-in for a VLM that writes real reward programs.

It reads the instruction (touch or pick-and-place, see ``instructions.py``), finds the named
objects among the request's keypoint labels, and answers with program *source* in the paper's
format (``num_stages``, ``stageN_guidance(keypoints, action_sequence)`` returning
``reward.mean()``). The reply goes through the same code extraction and sandbox as any model's.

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
gripper closed on a grasp stage -> advance, unless the measured finger opening is below
``EMPTY_GRIP_OPENING`` (the fingers met each other, not the object: the grasp missed) -> stay on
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

import re

import numpy as np

from rewards.vlm.client import Query, VLMClient
from rewards.vlm.instructions import ParsedInstruction, parse_instruction
from rewards.vlm.registry import register_backend
from rewards.vlm.schema import RewardRequest, StageRequest

HOVER_M = 0.10  # hover height above the release point during transport, metres
PLACE_FUNNEL_M = 0.03  # horizontal distance to the destination's centre inside which the descent starts
APPROACH_M = 0.03  # fingertips above the object's top while not yet over it, metres
FUNNEL_M = 0.02  # horizontal distance to the grasp point inside which the descent starts, metres
CLEARANCE_M = 0.01  # released object's bottom above the destination's top, metres
# Closed fingers read ~0.48 around a 4 cm cube and ~0 around nothing (sim.robot.gripper_opening).
EMPTY_GRIP_OPENING = 0.25

_WEIGHTS = """\
    T = action_sequence.shape[1]
    timesteps = torch.arange(T, device=action_sequence.device)
    final_start = int({late} * T)
    weights = torch.where(timesteps >= final_start,
                          torch.tensor(3.0, device=action_sequence.device),
                          torch.tensor(1.0, device=action_sequence.device))
    weights = weights / weights.sum()
"""

_APPROACH = """\
def stage{n}_guidance(keypoints, action_sequence):
    # {comment}
{weights}
    target_idx = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    target_pos = keypoints[target_idx].mean(dim=0)
    dists = torch.norm(action_sequence - target_pos, dim=-1)
    reward = -(dists ** 2 * weights).sum(dim=1)
    return reward.mean()
"""

_GRASP = """\
def stage{n}_guidance(keypoints, action_sequence):
    # {comment}
{weights}
    target_idx = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    grasp_pos = keypoints[target_idx].mean(dim=0){offset}
    xy_dist = torch.norm(action_sequence[..., :2] - grasp_pos[:2], dim=-1)
    # height target: {lift:.3f} m above the grasp point (clear of the object's top) until the
    # gripper is within {funnel:.3f} m of it horizontally, then down (a descent beside the object
    # knocks it away); gated on a detached distance so the gate never pushes the gripper
    # sideways. The horizontal error weighs {xy_weight:.1f}x: enough that hovering over the
    # object beats hovering at the funnel's rim, where the height target is still high.
    over = torch.clamp(xy_dist.detach() / {funnel:.3f}, max=1.0) ** 2
    z_dist = torch.abs(action_sequence[..., 2] - (grasp_pos[2] + {lift:.3f} * over))
    reward = -(({xy_weight:.1f} * xy_dist ** 2 + z_dist ** 2) * weights).sum(dim=1)
    return reward.mean()
"""

_PLACE = """\
def stage{n}_guidance(keypoints, action_sequence):
    # {comment}
{weights}
    dest_idx = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    dest_center = keypoints[dest_idx].mean(dim=0){offset}
    release_z = dest_center[2] + {dz_low:.3f}
    hover_z = dest_center[2] + {dz_high:.3f}
    xy_dist = torch.norm(action_sequence[..., :2] - dest_center[:2], dim=-1)
    # height target: the hover height until the gripper is within {funnel:.3f} m of the centre
    # horizontally, then down to the release height, flat near the centre (gated on a detached
    # distance, as the grasp): the chunk lowers the object as soon as it is over the {dest}
    over = torch.clamp(xy_dist.detach() / {funnel:.3f}, max=1.0) ** 4
    z_target = release_z + (hover_z - release_z) * over
    z_dist = torch.abs(action_sequence[..., 2] - z_target)
    reward = -((xy_dist ** 2 + z_dist ** 2) * weights).sum(dim=1)
    return reward.mean()
"""


def funnel_xy_weight(lift: float, funnel: float = FUNNEL_M) -> float:
    """Weight of the grasp stage's squared horizontal error against its squared height error.

    At the approach height, a point ``r`` from the grasp point inside the funnel costs
    ``k r² + lift² (1 - r² / funnel²)²``; it falls all the way in (no ring of optima around
    the object) when ``k > 2 lift² / funnel²``. Returns 1.5 times that bound, at least 1.
    """
    return max(1.0, 3.0 * (lift / funnel) ** 2)


def _indices(labels: list[str], name: str) -> list[int]:
    return [i for i, label in enumerate(labels) if label == name]


def _centre_offset(kp: np.ndarray, idx: list[int], centre: list[float] | None) -> tuple[np.ndarray, str]:
    """(centre (3,), source text adding it to the mean of keypoints ``idx``): the object's
    estimated centre where the request has one, else the keypoint mean itself (no text)."""
    mean = kp[idx].mean(axis=0)
    if centre is None:
        return mean, ""
    dx, dy, dz = np.asarray(centre) - mean
    return np.asarray(centre, dtype=np.float64), (
        f" + torch.tensor([{dx:.4f}, {dy:.4f}, {dz:.4f}], device=keypoints.device)"
        "  # to the estimated centre")


def touch_source(parsed: ParsedInstruction, request: RewardRequest) -> str:
    idx = _indices(request.labels, parsed.target)
    return (
        "# Task breakdown:\n"
        f"# Stage 1: Move the gripper to touch the {parsed.target}\n\n"
        "num_stages = 1\n\n"
        + _APPROACH.format(n=1, comment=f"pull the trajectory to the centre of the {parsed.target}",
                           weights=_WEIGHTS.format(late=0.7), idx=idx)
    )


def place_source(parsed: ParsedInstruction, request: RewardRequest) -> str:
    kp = np.asarray(request.keypoints)
    src, dst = _indices(request.labels, parsed.target), _indices(request.labels, parsed.destination)
    lowest = float(kp[:, 2].min())  # stands in for the table
    # the gripper holds the object about half-way up: half its visible height above the table
    src_top = float(kp[src, 2].max())
    grasp_height = float(np.clip((src_top - lowest) / 2, 0.01, 0.10))
    grasp_centre, grasp_offset = _centre_offset(kp, src, request.centres.get(parsed.target))
    lift = src_top - grasp_centre[2] + APPROACH_M
    dest_centre, dest_offset = _centre_offset(kp, dst, request.centres.get(parsed.destination))
    dz_low = float(kp[dst, 2].max()) + grasp_height + CLEARANCE_M - dest_centre[2]
    return (
        "# Task breakdown:\n"
        f"# Stage 1: Move the gripper to grasp the {parsed.target}\n"
        f"# Stage 2: Carry the {parsed.target} above the {parsed.destination} and lower it onto it\n\n"
        "num_stages = 2\n\n"
        + _GRASP.format(n=1, comment=f"grasp: over the centre of the {parsed.target}, then down to it",
                        weights=_WEIGHTS.format(late=0.7), idx=src, offset=grasp_offset, lift=lift,
                        funnel=FUNNEL_M, xy_weight=funnel_xy_weight(lift))
        + "\n"
        + _PLACE.format(n=2, comment=f"place: xy over the {parsed.destination}, hover, then lower",
                        weights=_WEIGHTS.format(late=0.6), idx=dst, offset=dest_offset, dz_low=dz_low,
                        dz_high=dz_low + HOVER_M, funnel=PLACE_FUNNEL_M, dest=parsed.destination)
    )


_GRASP_WORDS = re.compile(r"\b(grasp|grab|pick|seize)\b", re.I)


def decide_stage(request: StageRequest) -> tuple[int, bool, str, str]:
    """(stage to answer, 0 = done; guidance on; decision word; evidence) for a stage query."""
    s, n = request.current_stage, request.num_stages
    grasp = bool(_GRASP_WORDS.search(request.stages[s - 1]))
    has_next = s < n
    missed = (grasp and bool(request.gripper_closed) and request.gripper_opening is not None
              and request.gripper_opening < EMPTY_GRIP_OPENING)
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
        objects = list(dict.fromkeys(request.labels))
        parsed = parse_instruction(request.instruction, objects)
        source = touch_source(parsed, request) if parsed.family == "touch" else place_source(parsed, request)
        lead = ("Here is the program again; I do not see a different way to write it."
                if query.kind == "repair" else
                f"The instruction is a {parsed.family} task; the program follows.")
        return f"{lead}\n\n```python\n{source}```\n"

"""Typed reward specs: a reward program as data, validated and compiled into program source.

A model (or the mock planner) may answer a reward request with a **spec** instead of code: JSON
that follows the published schema ``rewards/vlm/reward_spec.schema.json`` (``SCHEMA``), e.g.

```json
{"stages": [
  {"description": "Move the gripper to grasp the red cube",
   "terms": [{"type": "grasp", "object": "red cube"}]},
  {"description": "Carry the red cube above the green plate and lower it onto it",
   "terms": [{"type": "place", "object": "green plate", "held": "red cube"}]}]}
```

``validate_spec(spec, request)`` checks the schema (``jsonschema``) and the request's facts (every
object is a keypoint label, indices in range, a positional term in every stage) and raises
``SpecInvalid`` with one line per problem. ``compile_spec(spec, request)`` writes the program
source (the paper's format); the geometry each term needs (object centres, tops, heights) is
read from the request's keypoints and centre estimates here, so a spec names objects, not
coordinates. The source is untrusted like any other and goes through ``rewards.compile_program``.

A stage of one positional term compiles to that term's function as the mock's templates wrote it
before specs existed (the same text, character for character: ``reach`` = touch, ``grasp``,
``place`` on); a stage of several terms sums them with their weights. Gripper terms
(``release``, ``keep_open``, ``keep_closed``) add no reward (the program sees positions only);
they are written into the source as comments and returned by ``stage_gripper_notes``.
"""

from __future__ import annotations

import functools
import json
import re
from importlib import resources
from typing import Any

import numpy as np

from rewards.vlm.errors import VLMError
from rewards.vlm.schema import RewardRequest

SCHEMA_FILE = "reward_spec.schema.json"

HOVER_M = 0.10  # hover height above the release point during transport, metres
PLACE_FUNNEL_M = 0.03  # horizontal distance to the destination's centre inside which the descent starts
APPROACH_M = 0.03  # fingertips above the object's top while not yet over it, metres
FUNNEL_M = 0.02  # horizontal distance to the grasp point inside which the descent starts, metres
CLEARANCE_M = 0.01  # released object's bottom above the destination's top, metres
LIFT_M = 0.10  # lift: height above the grasp point
PUSH_M = 0.10  # push / articulate: default travel
PRESS_M = 0.02  # press: default depth below the top
PRESS_HOVER_M = 0.05  # press: start this far above the top
HAND_SPAN_M = 0.08  # widest object the open hand closes around; wider ones are pinched at the rim
RIM_INSET_M = 0.002  # rim grasp: fingers this far inside the object's seen horizontal edge
RIM_PINCH_M = 0.018  # rim grasp: grasp point this far below the object's top

POSITIONAL = ("reach", "grasp", "lift", "carry_over", "place", "push", "articulate", "press")
GRIPPER = ("release", "keep_open", "keep_closed")
NEEDS_OBJECT = POSITIONAL
NEEDS_DIRECTION = ("push", "articulate")
LATE = {"reach": 0.7, "grasp": 0.7, "place": 0.6, "carry_over": 0.6, "lift": 0.6, "push": 0.6,
        "articulate": 0.6, "press": 0.6}


class SpecInvalid(VLMError, ValueError):
    """A reward spec does not follow the schema or does not fit the request (one problem a line)."""


@functools.lru_cache(maxsize=1)
def load_schema() -> dict[str, Any]:
    """The published JSON Schema (package data beside this module)."""
    return json.loads(resources.files("rewards.vlm").joinpath(SCHEMA_FILE).read_text())


SCHEMA = load_schema()


def scene_schema(request: RewardRequest) -> dict[str, Any]:
    """The schema narrowed to one request, for constrained decoding: ``object`` and ``held``
    are enums of the scene's labels, keypoint indices lie in 0..K-1, and each term is one of
    ``_TERM_VARIANTS`` (a positional term names its object, a push or articulate term its
    direction). Anything it accepts the published schema accepts too (validation always uses
    the published one)."""
    schema = json.loads(json.dumps(SCHEMA))
    names = sorted(set(request.labels))
    term = schema["$defs"]["term"]
    props = term["properties"]
    for key in ("object", "held"):
        props[key] = {"enum": names, "description": props[key].get("description", "")}
    props["keypoints"]["items"]["maximum"] = request.num_keypoints - 1
    schema["$defs"]["term"] = {"anyOf": [_term_variant(term, kinds, required) for kinds, required in _TERM_VARIANTS]}
    return schema


# The per-kind requirements ``validate_spec`` checks after parsing (NEEDS_OBJECT,
# NEEDS_DIRECTION), as schema variants a grammar can enforce while decoding: a small local model
# (Gemma 3 270M) left a push's direction out.
_TERM_VARIANTS = (
    (NEEDS_DIRECTION, ("type", "object", "direction")),
    (tuple(k for k in NEEDS_OBJECT if k not in NEEDS_DIRECTION), ("type", "object")),
    (tuple(k for k in POSITIONAL + GRIPPER if k not in NEEDS_OBJECT), ("type",)),
)


def _term_variant(term: dict[str, Any], kinds: tuple[str, ...], required: tuple[str, ...]) -> dict[str, Any]:
    """``term`` narrowed to the types ``kinds``, with the fields ``required``."""
    props = dict(term["properties"], type={**term["properties"]["type"], "enum": list(kinds)})
    return {**term, "properties": props, "required": list(required)}


# ------------------------------------------------------------------------------- reading replies

_JSON_FENCE = re.compile(r"```[ \t]*(?:json|JSON)?[ \t]*\n(.*?)(?:```|\Z)", re.S)


def extract_spec(reply: str) -> dict[str, Any]:
    """The JSON object in a reply: a ```json block, else the first ``{`` ... that parses."""
    text = (reply or "").strip()
    candidates = [m.group(1) for m in _JSON_FENCE.finditer(text)] + [text]
    decoder = json.JSONDecoder()
    for cand in candidates:
        start = cand.find("{")
        while start != -1:
            try:
                obj, _ = decoder.raw_decode(cand, start)
            except json.JSONDecodeError:
                start = cand.find("{", start + 1)
                continue
            if isinstance(obj, dict):
                return obj
            start = cand.find("{", start + 1)
    raise SpecInvalid("the reply holds no JSON object; answer with one JSON object "
                      '{"stages": [...]} that follows the reward spec schema')


# ------------------------------------------------------------------------------------ validation

def _schema_errors(spec: Any) -> list[str]:
    import jsonschema

    validator = jsonschema.Draft202012Validator(SCHEMA)
    out = []
    for err in sorted(validator.iter_errors(spec), key=lambda e: list(e.absolute_path)):
        where = "/".join(str(p) for p in err.absolute_path) or "(top level)"
        out.append(f"{where}: {err.message[:200]}")
    return out


def validate_spec(spec: Any, request: RewardRequest) -> None:
    """Raise ``SpecInvalid`` listing every problem: schema first, then the request's facts."""
    problems = _schema_errors(spec)
    if problems:
        raise SpecInvalid("reward spec does not follow the schema: " + "; ".join(problems[:8]))
    labels = set(request.labels)
    k = request.num_keypoints
    objects = sorted(labels)
    for s, stage in enumerate(spec["stages"], start=1):
        if not any(t["type"] in POSITIONAL for t in stage["terms"]):
            problems.append(f"stages/{s - 1}: no positional term (only {[t['type'] for t in stage['terms']]}); "
                            f"add one of {list(POSITIONAL)}")
        for j, term in enumerate(stage["terms"]):
            where = f"stages/{s - 1}/terms/{j}"
            kind = term["type"]
            for key in ("object", "held"):
                name = term.get(key)
                if name is not None and name not in labels:
                    problems.append(f"{where}: {key} {name!r} labels no keypoint; objects: {objects}")
            if kind in NEEDS_OBJECT and "object" not in term and "keypoints" not in term:
                problems.append(f"{where}: a {kind} term needs 'object' (one of {objects}) or 'keypoints'")
            bad = [i for i in term.get("keypoints", []) if i >= k]
            if bad:
                problems.append(f"{where}: keypoint indices {bad} out of range (0..{k - 1})")
            a = term.get("approach")
            if a is not None and float(np.linalg.norm(a)) < 1e-6:
                problems.append(f"{where}: 'approach' must not be zero")
            if kind in NEEDS_DIRECTION:
                d = term.get("direction")
                if d is None:
                    problems.append(f"{where}: a {kind} term needs 'direction' [dx, dy, dz]")
                elif float(np.linalg.norm(d)) < 1e-6:
                    problems.append(f"{where}: 'direction' must not be zero")
    if problems:
        raise SpecInvalid("reward spec does not fit the scene: " + "; ".join(problems[:8]))


# ------------------------------------------------------------------------------------- geometry

def _indices(request: RewardRequest, term: dict[str, Any]) -> list[int]:
    if "keypoints" in term:
        return [int(i) for i in term["keypoints"]]
    return [i for i, label in enumerate(request.labels) if label == term["object"]]


def _object_indices(request: RewardRequest, name: str) -> list[int]:
    return [i for i, label in enumerate(request.labels) if label == name]


def _centre_offset(kp: np.ndarray, idx: list[int], centre: list[float] | None) -> tuple[np.ndarray, str]:
    """(centre (3,), source text adding it to the mean of keypoints ``idx``): the object's
    estimated centre where the request has one, else the keypoint mean itself (no text). The
    text ends in a comment: any further term goes before it (``_shifted``)."""
    mean = kp[idx].mean(axis=0)
    if centre is None:
        return mean, ""
    dx, dy, dz = np.asarray(centre) - mean
    return np.asarray(centre, dtype=np.float64), (
        f" + torch.tensor([{dx:.4f}, {dy:.4f}, {dz:.4f}], device=keypoints.device)"
        "  # to the estimated centre")


def _shifted(offset: str, by: np.ndarray) -> str:
    """``offset`` (from ``_centre_offset``) with ``+ by (3,)`` put in front of it, not after
    its trailing comment (where it was commented out: traced, a push reached the plate's centre
    instead of behind it, experiments/029-libero-goal session 4)."""
    return f" + {_vec(np.asarray(by, dtype=float))}" + offset


def _vec(v: np.ndarray) -> str:
    return f"torch.tensor([{v[0]:.4f}, {v[1]:.4f}, {v[2]:.4f}], device=keypoints.device)"


def funnel_xy_weight(lift: float, funnel: float = FUNNEL_M) -> float:
    """Weight of the grasp stage's squared horizontal error against its squared height error.

    At the approach height, a point ``r`` from the grasp point inside the funnel costs
    ``k r² + lift² (1 - r² / funnel²)²``; it falls all the way in (no ring of optima around
    the object) when ``k > 2 lift² / funnel²``. Returns 1.5 times that bound, at least 1.
    """
    return max(1.0, 3.0 * (lift / funnel) ** 2)


def _held_height(kp: np.ndarray, request: RewardRequest, held: str | None) -> float:
    """Half the carried object's visible height above the table (the lowest keypoint of the
    scene), clipped to [1, 10] cm: where the fingers hold it."""
    lowest = float(kp[:, 2].min())  # stands in for the table
    if held is None:
        return 0.02
    src = _object_indices(request, held)
    src_top = float(kp[src, 2].max())
    return float(np.clip((src_top - lowest) / 2, 0.01, 0.10))


# ------------------------------------------------------------------------------------ templates
# ``{s}`` suffixes the local names of a term inside a composed stage ("" for a lone term). With
# an empty suffix the text is what the mock's templates produced before specs.

_WEIGHTS = """\
    T{s} = action_sequence.shape[1]
    timesteps{s} = torch.arange(T{s}, device=action_sequence.device)
    final_start{s} = int({late} * T{s})
    weights{s} = torch.where(timesteps{s} >= final_start{s},
                          torch.tensor(3.0, device=action_sequence.device),
                          torch.tensor(1.0, device=action_sequence.device))
    weights{s} = weights{s} / weights{s}.sum()
"""

_REACH = """\
    target_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    target_pos{s} = keypoints[target_idx{s}].mean(dim=0){offset}
    dists{s} = torch.norm(action_sequence - target_pos{s}, dim=-1)
    reward{s} = -(dists{s} ** 2 * weights{s}).sum(dim=1)
"""

_GRASP = """\
    target_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    grasp_pos{s} = keypoints[target_idx{s}].mean(dim=0){offset}
    xy_dist{s} = torch.norm(action_sequence[..., :2] - grasp_pos{s}[:2], dim=-1)
    # height target: {lift:.3f} m above the grasp point (clear of the object's top) until the
    # gripper is within {funnel:.3f} m of it horizontally, then down (a descent beside the object
    # knocks it away); gated on a detached distance so the gate never pushes the gripper
    # sideways. The horizontal error weighs {xy_weight:.1f}x: enough that hovering over the
    # object beats hovering at the funnel's rim, where the height target is still high.
    over{s} = torch.clamp(xy_dist{s}.detach() / {funnel:.3f}, max=1.0) ** 2
    z_dist{s} = torch.abs(action_sequence[..., 2] - (grasp_pos{s}[2] + {lift:.3f} * over{s}))
    reward{s} = -(({xy_weight:.1f} * xy_dist{s} ** 2 + z_dist{s} ** 2) * weights{s}).sum(dim=1)
"""

# a grasp from the side (a handle on a cabinet's face): the vertical grasp's funnel laid along
# the approach direction instead of the vertical
_SIDE_GRASP = """\
    target_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    grasp_pos{s} = keypoints[target_idx{s}].mean(dim=0){offset}
    approach{s} = {approach}  # unit, from the grasp point toward where the hand comes from
    rel{s} = action_sequence - grasp_pos{s}
    along{s} = (rel{s} * approach{s}).sum(dim=-1)
    side_dist{s} = torch.norm(rel{s} - along{s}[..., None] * approach{s}, dim=-1)
    # stand-off target: {lift:.3f} m out along the approach until the gripper is within
    # {funnel:.3f} m of the approach line, then in to the grasp point (gated on a detached
    # distance, as the grasp from above); the off-line error weighs {xy_weight:.1f}x
    over{s} = torch.clamp(side_dist{s}.detach() / {funnel:.3f}, max=1.0) ** 2
    along_dist{s} = torch.abs(along{s} - {lift:.3f} * over{s})
    reward{s} = -(({xy_weight:.1f} * side_dist{s} ** 2 + along_dist{s} ** 2) * weights{s}).sum(dim=1)
"""

# an object wider than the hand: the grasp point is anywhere on the rim circle, so the horizontal
# error is the distance to that circle and the frozen policy keeps its own choice of rim point
_RIM_GRASP = """\
    target_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    centre{s} = keypoints[target_idx{s}].mean(dim=0){offset}
    from_centre{s} = torch.norm(action_sequence[..., :2] - centre{s}[:2], dim=-1)
    ring_dist{s} = torch.abs(from_centre{s} - {radius:.3f})
    # height target: {lift:.3f} m above the pinch point ({drop:.3f} m from the centre's height)
    # until the gripper is within {funnel:.3f} m of the rim circle horizontally, then down (gated
    # on a detached distance, as the centre grasp)
    over{s} = torch.clamp(ring_dist{s}.detach() / {funnel:.3f}, max=1.0) ** 2
    z_dist{s} = torch.abs(action_sequence[..., 2] - (centre{s}[2] + {drop:.3f} + {lift:.3f} * over{s}))
    reward{s} = -(({xy_weight:.1f} * ring_dist{s} ** 2 + z_dist{s} ** 2) * weights{s}).sum(dim=1)
"""

_PLACE = """\
    dest_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    dest_center{s} = keypoints[dest_idx{s}].mean(dim=0){offset}
    release_z{s} = dest_center{s}[2] + {dz_low:.3f}
    hover_z{s} = dest_center{s}[2] + {dz_high:.3f}
    xy_dist{s} = torch.norm(action_sequence[..., :2] - dest_center{s}[:2], dim=-1)
    # height target: the hover height until the gripper is within {funnel:.3f} m of the centre
    # horizontally, then down to the release height, flat near the centre (gated on a detached
    # distance, as the grasp): the chunk lowers the object as soon as it is over the {dest}
    over{s} = torch.clamp(xy_dist{s}.detach() / {funnel:.3f}, max=1.0) ** 4
    z_target{s} = release_z{s} + (hover_z{s} - release_z{s}) * over{s}
    z_dist{s} = torch.abs(action_sequence[..., 2] - z_target{s})
    reward{s} = -((xy_dist{s} ** 2 + z_dist{s} ** 2) * weights{s}).sum(dim=1)
"""

_CARRY = """\
    dest_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    dest_center{s} = keypoints[dest_idx{s}].mean(dim=0){offset}
    # hold the carried object {dz_high:.3f} m above the {dest}'s centre
    carry_pos{s} = dest_center{s} + torch.tensor([0.0, 0.0, {dz_high:.3f}], device=keypoints.device)
    dists{s} = torch.norm(action_sequence - carry_pos{s}, dim=-1)
    reward{s} = -(dists{s} ** 2 * weights{s}).sum(dim=1)
"""

# push / press: a straight path from a start point to an end point, the first 30% of the chunk
# at the start, then moving evenly to the end (time-indexed, as the chunk is).
_PATH = """\
    path_idx{s} = torch.tensor({idx}, dtype=torch.long, device=keypoints.device)
    anchor{s} = keypoints[path_idx{s}].mean(dim=0){offset}
    # {what}
    start{s} = anchor{s} + {start}
    end{s} = anchor{s} + {end}
    progress{s} = torch.clamp((timesteps{s}.float() / max(T{s} - 1, 1) - 0.3) / 0.7, min=0.0, max=1.0)
    path{s} = start{s} + (end{s} - start{s}) * progress{s}[:, None]
    dists{s} = torch.norm(action_sequence - path{s}, dim=-1)
    reward{s} = -(dists{s} ** 2 * weights{s}).sum(dim=1)
"""


def _term_body(term: dict[str, Any], request: RewardRequest, held: str | None, s: str) -> tuple[str, str]:
    """(lines computing ``reward{s}`` (B,), one-line comment) for a positional term."""
    kp = np.asarray(request.keypoints)
    kind = term["type"]
    idx = _indices(request, term)
    name = term.get("object") or f"keypoints {idx}"
    centre_of = request.centres.get(term["object"]) if "object" in term and "keypoints" not in term else None
    weights = _WEIGHTS.format(late=LATE[kind], s=s) + "\n"
    if kind == "reach":
        offset = ""
        if term.get("at") == "centre":
            _, offset = _centre_offset(kp, idx, centre_of)
        if "offset_m" in term:
            offset = _shifted(offset, term["offset_m"])
        return weights + _REACH.format(idx=idx, offset=offset, s=s), \
            f"pull the trajectory to the centre of the {name}"
    if kind == "grasp":
        grasp_centre, offset = _centre_offset(kp, idx, centre_of)
        extent = request.extents.get(term["object"]) if centre_of is not None else None
        if "approach" in term:
            a = np.asarray(term["approach"], dtype=float)
            a = a / np.linalg.norm(a)
            # clear of the part's near face: half its extent along the approach, plus the approach gap
            half = 0.0 if extent is None else float(np.abs(a) @ np.asarray(extent)) / 2
            lift = half + APPROACH_M
            return weights + _SIDE_GRASP.format(idx=idx, offset=offset, approach=_vec(a), lift=lift,
                                                funnel=FUNNEL_M, xy_weight=funnel_xy_weight(lift), s=s), \
                f"grasp: in front of the {name} along [{a[0]:.2f}, {a[1]:.2f}, {a[2]:.2f}], then in to it"
        width = None if extent is None else max(extent[0], extent[1])
        if width is not None and width > HAND_SPAN_M:
            radius = width / 2 - RIM_INSET_M
            drop = extent[2] / 2 - RIM_PINCH_M  # the pinch point below the top, from the centre
            lift = RIM_PINCH_M + APPROACH_M
            return weights + _RIM_GRASP.format(idx=idx, offset=offset, radius=radius, drop=drop,
                                               lift=lift, funnel=FUNNEL_M,
                                               xy_weight=funnel_xy_weight(lift), s=s), \
                f"grasp: the {name} is wider than the hand, pinch its rim"
        lift = float(kp[idx, 2].max()) - grasp_centre[2] + APPROACH_M
        return weights + _GRASP.format(idx=idx, offset=offset, lift=lift, funnel=FUNNEL_M,
                                       xy_weight=funnel_xy_weight(lift), s=s), \
            f"grasp: over the centre of the {name}, then down to it"
    if kind in ("place", "carry_over"):
        held = term.get("held", held)
        dest_centre, offset = _centre_offset(kp, idx, centre_of)
        if "offset_m" in term:  # e.g. inside a drawer: behind the handle that names it
            offset = _shifted(offset, term["offset_m"])
        grasp_height = _held_height(kp, request, held)
        if kind == "place" and term.get("relation", "on") == "in":
            # inside: the carried object's bottom just above the destination's centre height
            dz_low = grasp_height + CLEARANCE_M
        else:
            dz_low = float(kp[idx, 2].max()) + grasp_height + CLEARANCE_M - dest_centre[2]
        dz_high = dz_low + float(term.get("height_m", HOVER_M))
        if kind == "carry_over":
            return weights + _CARRY.format(idx=idx, offset=offset, dz_high=dz_high, dest=name, s=s), \
                f"carry: hold it above the {name}"
        return weights + _PLACE.format(idx=idx, offset=offset, dz_low=dz_low, dz_high=dz_high,
                                       funnel=PLACE_FUNNEL_M, dest=name, s=s), \
            f"place: xy over the {name}, hover, then lower"
    if kind == "lift":
        centre, offset = _centre_offset(kp, idx, centre_of)
        up = np.array([0.0, 0.0, float(term.get("height_m", LIFT_M))])
        return weights + _REACH.format(idx=idx, offset=_shifted(offset, up), s=s), \
            f"lift: {up[2]:.3f} m above the {name}'s centre"
    # push / articulate / press: relative to the anchor (the object's centre or handle)
    centre, offset = _centre_offset(kp, idx, centre_of if kind == "push" else None)
    if kind == "press":
        top = float(kp[idx, 2].max()) - centre[2]
        depth = float(term.get("distance_m", PRESS_M))
        start, end = np.array([0.0, 0.0, top + PRESS_HOVER_M]), np.array([0.0, 0.0, top - depth])
        what = f"press: from {PRESS_HOVER_M:.3f} m above the {name}'s top down to {depth:.3f} m below it"
    else:
        d = np.asarray(term["direction"], dtype=float)
        d = d / np.linalg.norm(d)
        dist = float(term.get("distance_m", PUSH_M))
        if kind == "push":
            # start behind the object (its keypoints' horizontal reach plus 2 cm), push through it
            radius = float(np.linalg.norm(kp[idx, :2] - centre[:2], axis=1).max()) + 0.02
            start, end = -d * radius, d * (dist - radius)
            what = f"push the {name} {dist:.3f} m along [{d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}]"
        else:
            # the hand holds the handle, whose joint keeps it on the line: reward the hand at
            # the handle's end point, wherever in the pull the chunk starts (a path from the
            # anchor asked every chunk to start back at the closed position: traced pulls
            # stalled short, experiments/029-libero-goal session 4)
            what = f"pull the {name} {dist:.3f} m along [{d[0]:.2f}, {d[1]:.2f}, {d[2]:.2f}]: to its end point"
            return weights + _REACH.format(idx=idx, offset=_shifted(offset, d * dist), s=s), what
    return weights + _PATH.format(idx=idx, offset=offset, start=_vec(start), end=_vec(end),
                                  what=what, s=s), what


def _gripper_note(term: dict[str, Any]) -> str:
    return {"release": "open the gripper to let the object go", "keep_open": "keep the gripper open",
            "keep_closed": "keep the gripper closed"}[term["type"]]


def stage_gripper_notes(spec: dict[str, Any]) -> list[list[str]]:
    """Per stage, the gripper intents its terms state (release / keep open / keep closed)."""
    return [[_gripper_note(t) for t in st["terms"] if t["type"] in GRIPPER] for st in spec["stages"]]


def _stage_source(n: int, stage: dict[str, Any], request: RewardRequest, held: str | None) -> str:
    terms = [t for t in stage["terms"] if t["type"] in POSITIONAL]
    notes = [f"    # gripper: {_gripper_note(t)} (not rewarded: the program sees positions only)\n"
             for t in stage["terms"] if t["type"] in GRIPPER]
    head = f"def stage{n}_guidance(keypoints, action_sequence):\n"
    if len(terms) == 1 and float(terms[0].get("weight", 1.0)) == 1.0:
        body, comment = _term_body(terms[0], request, held, "")
        return head + f"    # {comment}\n" + "".join(notes) + body + "    return reward.mean()\n"
    parts = [head, f"    # {len(terms)} terms, summed with their weights\n", *notes]
    total = []
    for j, term in enumerate(terms, start=1):
        body, comment = _term_body(term, request, held, f"_{j}")
        w = float(term.get("weight", 1.0))
        parts.append(f"    # term {j} (weight {w:g}): {comment}\n" + body)
        total.append(f"{w:g} * reward_{j}")
    parts.append(f"    reward = {' + '.join(total)}\n    return reward.mean()\n")
    return "".join(parts)


def compile_spec(spec: dict[str, Any], request: RewardRequest) -> str:
    """Program source for a spec (validated first; raises ``SpecInvalid``)."""
    validate_spec(spec, request)
    stages = spec["stages"]
    lines = ["# Task breakdown:\n"]
    lines += [f"# Stage {n}: {' '.join(st['description'].split())}\n" for n, st in enumerate(stages, start=1)]
    lines.append(f"\nnum_stages = {len(stages)}\n\n")
    funcs = []
    held: str | None = None
    for n, stage in enumerate(stages, start=1):
        funcs.append(_stage_source(n, stage, request, held))
        for t in stage["terms"]:  # the object a grasp term takes is carried by later stages
            if t["type"] == "grasp" and "object" in t:
                held = t["object"]
    return "".join(lines) + "\n".join(funcs)


def spec_targets(spec: dict[str, Any]) -> dict[str, str]:
    """The objects a spec acts on, by role: the first term's object of each kind
    (``{"grasp": "red cube", "place": "green plate"}``)."""
    out: dict[str, str] = {}
    for st in spec["stages"]:
        for t in st["terms"]:
            if "object" in t and t["type"] in POSITIONAL:
                out.setdefault(t["type"], t["object"])
    return out

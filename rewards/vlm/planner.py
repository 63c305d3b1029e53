"""The mock VLM's planner: an instruction plus a reward request's scene -> a reward spec.

It reads the instruction as clauses ("pick up X and place it on Y", "open the top drawer and
put the bowl inside") and composes typed terms (``rewards.vlm.spec``) for each goal it knows:

| goal | words | stages |
|---|---|---|
| touch | touch, tap, reach, poke, press on, go / move (the gripper) to | reach X |
| pick and place | put, place, move, stack, set, drop, bring, carry, transfer, take ... on / onto / in / into / to Y; pick up X and put it on Y | grasp X; place on / in Y |
| pick | pick up, grab, grasp, lift X | grasp X; lift X |
| open / close | open / close / shut the (top / middle / bottom) drawer / door (of Y) | grasp the handle (from the front where perception labels the handle); pull it open (or reach it; push it shut) along the owner's centre -> handle direction |
| turn on / off | turn / switch on / off the stove (its knob) | reach the knob; press it |
| push | push / slide / shove X (forward, back, left, right, to / toward Y, to the front of Y) | reach behind X; push X |

Objects are named through ``grounding`` (labels, relations such as "between the plate and the
ramekin", "next to the cookie box", "on the stove", parts). Directions are the robot's, from
the request's ``robot_base`` and ``robot_yaw`` (worlds differ: the tabletop's base is the world
origin, LIBERO's stands at x = -0.66 m): "the front of Y" is Y's side facing the robot base,
"forward" / "back" away from / toward the base, "left" / "right" along the robot's left axis.

Anything else raises ``VLMCannotAnswer`` with ``UNDERSTOOD``: the runner then runs the episode
unsteered and counts it. The planner never decides success: the world's task does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rewards.vlm.errors import VLMCannotAnswer
from rewards.vlm.grounding import (
    CONTAINERS,
    SELF_WORDS,
    Grounded,
    Scene,
    canon_word,
    ground,
    owner_of,
    tokens,
)
from rewards.vlm.schema import RewardRequest

UNDERSTOOD = (
    "the mock VLM plans: touch X (touch/tap/reach/poke/go to); put X on/in Y "
    "(put/place/move/stack/set/drop/bring/carry/take, or 'pick up X and place it on Y'); "
    "pick up X; open/close the (top/middle/bottom) drawer or door of Y; turn on/off the stove; "
    "push X (forward/back/left/right, to/toward Y, to the front of Y); and two of these joined "
    "by 'and' / 'then'. Objects are named by their words and, when several fit, by a relation: "
    "between A and B, next to/near/beside A, on A, in A, from the table centre, left/right/"
    "front/back. Use --vlm openai for other instructions."
)

TOUCH_VERBS = {"touch", "tap", "reach", "poke", "press", "contact", "hit", "approach", "nudge",
               "go", "point"}
PLACE_VERBS = {"put", "place", "move", "stack", "set", "drop", "bring", "carry", "transfer", "lay",
               "position", "deposit", "take", "insert", "return", "relocate", "load", "store"}
PICK_VERBS = {"pick", "grab", "grasp", "lift", "seize", "get", "fetch", "collect", "pickup", "raise", "hold"}
OPEN_VERBS = {"open", "pull"}
CLOSE_VERBS = {"close", "shut"}
PUSH_VERBS = {"push", "slide", "shove", "nudge"}
TURN_VERBS = {"turn", "switch"}
ALL_VERBS = TOUCH_VERBS | PLACE_VERBS | PICK_VERBS | OPEN_VERBS | CLOSE_VERBS | PUSH_VERBS | TURN_VERBS

# destination prepositions, longest first so "on top of" wins over "on"
DEST_PREPS = sorted([("on", "top", "of"), ("onto", "the", "top", "of"), ("onto",), ("atop",), ("into",),
                     ("on",), ("in",), ("inside",), ("over",), ("to",), ("toward",), ("towards",),
                     ("in", "the", "middle", "of")], key=len, reverse=True)
IN_PREPS = {"in", "into", "inside"}
PRONOUNS = {"it", "them", "this", "that", "one"}
DIRECTIONS = {"forward": "away", "forwards": "away", "away": "away", "ahead": "away", "back": "toward",
              "backward": "toward", "backwards": "toward", "closer": "toward", "left": "left",
              "right": "right"}
OPEN_DISTANCE_M = 0.15  # how far a drawer or door handle is pulled (LIBERO: open past 0.14 of its 0.16 m travel)
FRONT_GAP_M = 0.05  # "the front of Y": this far out from Y's edge, toward the robot


@dataclass
class Goal:
    """One clause: kind (touch, place, pick, open, close, turn_on, turn_off, push), its object,
    destination and words."""

    kind: str
    obj: Grounded | None = None
    dest: Grounded | None = None
    relation: str = "on"
    words: list[str] = field(default_factory=list)
    direction_words: list[str] = field(default_factory=list)


def _verb_at(words: list[str]) -> int | None:
    return next((i for i, w in enumerate(words) if w in ALL_VERBS), None)


def split_clauses(words: list[str]) -> list[list[str]]:
    """Split at "and" / "then" / "," followed (perhaps after "then") by a verb."""
    clauses, cur = [], []
    i = 0
    while i < len(words):
        w = words[i]
        j = i + 1
        if w in ("and", "then"):
            while j < len(words) and words[j] in ("then", "and", "also", "please", "finally"):
                j += 1
            if j < len(words) and words[j] in ALL_VERBS and cur and _verb_at(cur) is not None:
                clauses.append(cur)
                cur = []
                i = j
                continue
        cur.append(w)
        i += 1
    if cur:
        clauses.append(cur)
    return clauses


def _find_last_prep(words: list[str], start: int) -> tuple[int, int] | None:
    """(index, length) of the last destination preposition at or after ``start`` that is not
    part of a relation ("next to", "close to")."""
    found = None
    i = start
    while i < len(words):
        for prep in DEST_PREPS:
            if tuple(words[i:i + len(prep)]) == prep:
                if not (prep == ("to",) and i > 0 and words[i - 1] in ("next", "close", "closest", "nearest")):
                    found = (i, len(prep))
                i += len(prep) - 1
                break
        i += 1
    return found


def _is_self(words: list[str]) -> bool:
    content = [w for w in words if w not in {"the", "a", "your", "my", "up"}]
    return not content or set(content) <= SELF_WORDS


def parse_goals(instruction: str, scene: Scene) -> list[Goal]:
    """The instruction's clauses as goals, objects grounded in ``scene``."""
    words = [w for w in tokens(instruction) if w not in ("please", "robot", "now", "can", "you", "could")]
    clauses = split_clauses(words)
    goals: list[Goal] = []
    for n, clause in enumerate(clauses):
        v = _verb_at(clause)
        if v is None:
            if goals:
                raise VLMCannotAnswer(f"mock VLM: no verb in the part {' '.join(clause)!r} of {instruction!r}; {UNDERSTOOD}")
            raise VLMCannotAnswer(f"mock VLM: {instruction!r} names no action it knows; {UNDERSTOOD}")
        later = clauses[n + 1:]
        if later and not set(clause[v + 1:]) - PARTICLES:  # "reach out and touch the cube"
            continue
        if later and clause[v] in PICK_VERBS | {"take", "move", "carry"} and _places_it(later[0]):
            # "pick up / take the bowl on the stove and put it on the plate": the first clause
            # only says which object; its prepositions are relations, not a destination
            goals.append(Goal("pick", _object(clause[v + 1:], instruction, scene, goals), words=clause))
            continue
        goals.append(_parse_clause(clause, v, instruction, scene, goals))
    return _merge(goals)


PARTICLES = {"out", "over", "up", "down", "ahead", "forward", "there", "here", "away", "please"}


def _places_it(clause: list[str]) -> bool:
    """The clause puts "it" somewhere ("place it on the plate", "then set it down on ..."), or
    puts the object just named there with no pronoun at all ("and set on plate": LIBERO-PRO's
    libero_spatial_lan)."""
    v = _verb_at(clause)
    if v is None or clause[v] not in PLACE_VERBS:
        return False
    return any(w in PRONOUNS for w in clause[v + 1:v + 3]) or _starts_with_prep(clause[v + 1:])


def _starts_with_prep(words: list[str]) -> bool:
    """``words`` open with a destination preposition ("on the plate", "down onto it")."""
    words = words[1:] if words[:1] == ["down"] else words
    return any(tuple(words[:len(p)]) == p for p in DEST_PREPS)


def _previous_object(goals: list[Goal]) -> Grounded | None:
    for g in reversed(goals):
        if g.kind in ("open", "close") and g.obj is not None:
            return g.obj
        if g.obj is not None:
            return g.obj
    return None


def _object(words: list[str], instruction: str, scene: Scene, goals: list[Goal]) -> Grounded:
    content = [w for w in words if w not in ("the", "a", "an", "up", "down")]
    if content and set(content) <= PRONOUNS:
        prev = _previous_object(goals)
        if prev is None:
            raise VLMCannotAnswer(f"mock VLM: {' '.join(words)!r} in {instruction!r} refers to nothing named before")
        return prev
    return ground(words, scene, instruction)


def _parse_clause(clause: list[str], v: int, instruction: str, scene: Scene, goals: list[Goal]) -> Goal:
    verb = clause[v]
    rest = clause[v + 1:]
    if verb in TURN_VERBS:
        on = "on" in rest[:3] or "up" in rest[:3]
        off = "off" in rest[:3]
        if not (on or off):
            raise VLMCannotAnswer(f"mock VLM: 'turn' in {instruction!r} needs 'on' or 'off'; {UNDERSTOOD}")
        obj_words = [w for w in rest if w not in ("on", "off", "up")]
        return Goal("turn_on" if on else "turn_off", _switch(obj_words, instruction, scene), words=clause)
    if verb in OPEN_VERBS | CLOSE_VERBS:
        rest = [w for w in rest if w not in ("open", "shut", "closed", "out", "wide", "all", "way")]
        target = _object(rest, instruction, scene, goals)
        return Goal("open" if verb in OPEN_VERBS else "close", target, words=clause)
    if verb in PUSH_VERBS and not (verb == "nudge" and not _has_direction(rest)):
        return _push_goal(rest, instruction, scene, goals, clause)
    if verb in PICK_VERBS and verb not in PLACE_VERBS:  # "pick up the bowl on the stove": a relation
        return Goal("pick", _object(rest, instruction, scene, goals), words=clause)
    if verb in PLACE_VERBS:
        found = _find_last_prep(rest, 0)
        if found is not None:
            at, length = found
            moved, dest = [w for w in rest[:at] if w != "down"], rest[at + length:]  # "set (it) down on"
            prep = rest[at]
            if verb in PICK_VERBS and rest[:1] == ["up"] and at == 0:
                found = None
            else:
                if _is_self(moved) and (moved or verb == "move" or _previous_object(goals) is None):
                    # "move (the gripper) to the red cube" is a touch; "... and set on the
                    # plate" moves the object named before
                    return Goal("touch", _object(dest, instruction, scene, goals), words=clause)
                if verb in PICK_VERBS and prep in ("from", "off"):
                    found = None
                else:
                    obj = _object(moved, instruction, scene, goals) if moved else _previous_object(goals)
                    if obj is None:
                        raise VLMCannotAnswer(f"mock VLM: {instruction!r} says where but not what to move")
                    if dest and not set(dest) <= {"the", "a", "it", "there"}:
                        dst = _object(dest, instruction, scene, goals)
                    else:  # "put the bowl inside" (the drawer just opened)
                        dst = _previous_object(goals)
                        if dst is None:
                            raise VLMCannotAnswer(f"mock VLM: {instruction!r} says {prep!r} but not what")
                    if dst.name == obj.name and dst.keypoints == obj.keypoints:
                        raise VLMCannotAnswer(f"mock VLM: {instruction!r} puts {obj.name!r} on itself")
                    relation = "in" if (prep in IN_PREPS and _is_container(dst, scene)) or dst.part == "drawer" else "on"
                    return Goal("place", obj, dst, relation, words=clause)
        if verb in PICK_VERBS or verb in ("take",):
            return Goal("pick", _object(rest, instruction, scene, goals), words=clause)
        if verb not in TOUCH_VERBS and verb != "move":
            raise VLMCannotAnswer(f"mock VLM: {instruction!r} says what to move but not where "
                                  "(expected '... on/onto/into <object>')")
    if verb in TOUCH_VERBS | {"move", "nudge"}:
        words = rest
        while words and words[0] in ("to", "for", "at", "toward", "towards", "on", "onto", "up"):
            words = words[1:]
        return Goal("touch", _object(words, instruction, scene, goals), words=clause)
    raise VLMCannotAnswer(f"mock VLM: {instruction!r}: the verb {verb!r} is not understood here; {UNDERSTOOD}")


def _is_container(g: Grounded, scene: Scene) -> bool:
    return bool(scene.words[g.name] & CONTAINERS) or g.part == "drawer"


def _switch(words: list[str], instruction: str, scene: Scene) -> Grounded:
    """The knob or switch of the named appliance ("the stove"), or the appliance itself."""
    g = ground(words, scene, instruction)
    if g.part is None:
        knobs = [o for o in scene.objects if scene.words[o] & {"knob", "switch", "button", "dial"}
                 and scene.words[o] & (scene.words[g.name] - {"knob", "switch", "button", "dial"})]
        if len(knobs) == 1:
            return Grounded(knobs[0], part="knob")
    return g


def _has_direction(words: list[str]) -> bool:
    return any(w in DIRECTIONS or w in ("to", "toward", "towards", "front") for w in words)


def _push_goal(rest: list[str], instruction: str, scene: Scene, goals: list[Goal], clause: list[str]) -> Goal:
    cut = next((i for i, w in enumerate(rest) if w in DIRECTIONS or w in ("to", "toward", "towards", "into",
                                                                          "onto", "until", "in")), len(rest))
    obj = _object(rest[:cut], instruction, scene, goals)
    return Goal("push", obj, words=clause, direction_words=rest[cut:])


def _merge(goals: list[Goal]) -> list[Goal]:
    """"pick up X" followed by "place it on Y" is one pick-and-place."""
    out: list[Goal] = []
    for g in goals:
        if out and out[-1].kind == "pick" and g.kind == "place" and g.obj == out[-1].obj:
            out[-1] = g
            continue
        out.append(g)
    return out


# ---------------------------------------------------------------------------------- terms

def _ref(g: Grounded) -> dict[str, Any]:
    out: dict[str, Any] = {"object": g.name}
    if g.keypoints is not None:
        out["keypoints"] = list(g.keypoints)
    return out


def _what(g: Grounded, scene: Scene) -> str:
    if g.part and g.part not in scene.words[g.name]:
        return f"{g.part} of the {g.name}"
    return g.name


def _opening(g: Grounded, scene: Scene) -> tuple[np.ndarray, float | None]:
    """(unit horizontal direction (3,) the drawer or door ``g`` opens in, the handle's horizontal
    distance out from its owner's centre in m, or None when not read from a labelled handle):
    from the owner's centre out through the handle (a handle sits on the face that opens), else
    toward the robot base (``Scene.toward_robot``, for the owner's keypoints in a band)."""
    owner = owner_of(g.name, scene)
    if owner is not None:
        d = scene.at(g) - scene.centre(owner)
        d[2] = 0.0
        n = float(np.linalg.norm(d))
        if n > 1e-3:
            return d / n, n
    return scene.toward_robot(scene.centre(g.name)), None


def _push_direction(goal: Goal, scene: Scene, instruction: str) -> tuple[np.ndarray, float]:
    words = goal.direction_words
    p = scene.at(goal.obj)
    named = [w for w in words if w in DIRECTIONS]
    target_words = words
    while target_words and target_words[0] in ("to", "toward", "towards", "the", "until", "it", "is", "reaches"):
        target_words = target_words[1:]
    if target_words and not (set(target_words) <= set(DIRECTIONS) | {"the", "of", "side", "a", "bit", "little"}):
        front = target_words[:1] == ["front"]
        if front:
            target_words = target_words[2:] if target_words[1:2] == ["of"] else target_words[1:]
        ref_g = ground(target_words, scene, instruction, exclude={goal.obj.name})
        ref = scene.at(ref_g)
        if front:
            ref = ref + scene.toward_robot(ref) * (scene.radius(ref_g.name) + FRONT_GAP_M)
        d = ref - p
        d[2] = 0.0
        dist = float(np.linalg.norm(d))
        if dist < 0.01:
            raise VLMCannotAnswer(f"mock VLM: {instruction!r}: the {goal.obj.name} is already there")
        return d / dist, float(np.clip(dist, 0.02, 0.5))
    kind = DIRECTIONS[named[0]] if named else "away"
    if kind == "left":
        d = scene.request.robot_left
    elif kind == "right":
        d = -scene.request.robot_left + 0.0  # + 0.0: no -0.0 entries in the printed plan
    elif kind == "toward":
        d = scene.toward_robot(p)
    else:
        d = -scene.toward_robot(p)
    return d, 0.10


def goal_stages(goal: Goal, scene: Scene, instruction: str) -> list[dict[str, Any]]:
    """Spec stages for one goal."""
    o = goal.obj
    what = _what(o, scene)
    if goal.kind == "touch":
        return [{"description": f"Move the gripper to touch the {what}",
                 "terms": [{"type": "reach", **_ref(o)}]}]
    if goal.kind == "pick":
        return [{"description": f"Move the gripper to grasp the {what}", "terms": [{"type": "grasp", **_ref(o)}]},
                {"description": f"Lift the {what} up", "terms": [{"type": "lift", **_ref(o)},
                                                                 {"type": "keep_closed"}]}]
    if goal.kind == "place":
        d = goal.dest
        dwhat = _what(d, scene)
        place = {"type": "place", **_ref(d), "held": o.name}
        if goal.relation == "in":
            place["relation"] = "in"
            axis, depth = _opening(d, scene)
            if d.part == "drawer" and depth is not None:  # inside the drawer: behind its handle
                place["offset_m"] = _round(-axis * depth)
            second = f"Carry the {what} above the {dwhat} and lower it into it"
        else:
            second = f"Carry the {what} above the {dwhat} and lower it onto it"
        return [{"description": f"Move the gripper to grasp the {what}", "terms": [{"type": "grasp", **_ref(o)}]},
                {"description": second, "terms": [place]}]
    if goal.kind in ("open", "close"):
        axis, depth = _opening(o, scene)
        if goal.kind == "open":
            grasp = {"type": "grasp", **_ref(o)}
            if depth is not None:  # a handle on the fixture's face: come at it from the front
                grasp["approach"] = _round(axis)
            return [{"description": f"Move the gripper to grasp the handle of the {what}",
                     "terms": [grasp]},
                    {"description": f"Pull the {what} open",
                     "terms": [{"type": "articulate", **_ref(o), "direction": _round(axis),
                                "distance_m": OPEN_DISTANCE_M}, {"type": "keep_closed"}]}]
        return [{"description": f"Move the gripper to the front of the {what}",
                 "terms": [{"type": "reach", **_ref(o), "offset_m": _round(axis * 0.02)}]},
                {"description": f"Push the {what} shut",
                 "terms": [{"type": "articulate", **_ref(o), "direction": _round(-axis),
                            "distance_m": OPEN_DISTANCE_M}]}]
    if goal.kind in ("turn_on", "turn_off"):
        word = "on" if goal.kind == "turn_on" else "off"
        return [{"description": f"Move the gripper to the {what}", "terms": [{"type": "reach", **_ref(o)}]},
                {"description": f"Press and turn the {what} {word}", "terms": [{"type": "press", **_ref(o)}]}]
    if goal.kind == "push":
        d, dist = _push_direction(goal, scene, instruction)
        behind = -d * (scene.radius(o.name) + 0.02)
        return [{"description": f"Move the gripper behind the {what}",
                 "terms": [{"type": "reach", **_ref(o), "at": "centre", "offset_m": _round(behind)}]},
                {"description": f"Push the {what} {dist:.2f} m",
                 "terms": [{"type": "push", **_ref(o), "direction": _round(d), "distance_m": round(dist, 3)}]}]
    raise VLMCannotAnswer(f"mock VLM: no plan for a {goal.kind} goal; {UNDERSTOOD}")


def _round(v: np.ndarray) -> list[float]:
    return [round(float(x), 4) for x in v]


def plan(request: RewardRequest) -> tuple[dict[str, Any], str]:
    """(reward spec, family word) for the request's instruction; ``VLMCannotAnswer`` otherwise.

    The family is "touch" or "place" for today's two tabletop templates, else the goals' kinds
    joined by "+" (e.g. "open+place").
    """
    scene = Scene(request)
    try:
        goals = parse_goals(request.instruction, scene)
        if len(goals) > 3:
            raise VLMCannotAnswer(f"mock VLM: {request.instruction!r} has {len(goals)} goals; it plans at most 3")
        stages = [st for g in goals for st in goal_stages(g, scene, request.instruction)]
        if len(stages) > 8:
            raise VLMCannotAnswer(f"mock VLM: {request.instruction!r} needs {len(stages)} stages; at most 8")
    except VLMCannotAnswer as e:
        if UNDERSTOOD in str(e):
            raise
        raise VLMCannotAnswer(f"{e}. {UNDERSTOOD}") from None
    family = "+".join(g.kind for g in goals)
    return {"stages": stages}, family


__all__ = ["UNDERSTOOD", "Goal", "canon_word", "goal_stages", "parse_goals", "plan"]

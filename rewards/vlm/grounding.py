"""Naming objects from what a reward request shows: keypoint labels, keypoints, centre estimates.

``Scene(request)`` holds each object's keypoints and centre (the request's estimate, else the
keypoints' mean); ``ground(words, scene)`` finds the one object a noun phrase names:

- by words: every content word of the phrase must be a word of the object's label, after
  lower-casing, dropping instance numbers ("akita_black_bowl_1" -> akita black bowl),
  singular forms and synonyms (block = cube, dish = plate, cupboard = cabinet, ...); a generic
  noun (box, object, container) may go unmatched when another word matched
  ("the cookie box" names "cookies 1");
- by relation, when several objects fit the words: "between A and B" (closest to the midpoint),
  "next to / beside / near / by / closest to A" (closest to A), "on / on top of A" (above A,
  closest), "in / inside A" (closest in 3D), "from / at the table centre" (closest to the table's
  centre: the "table" object where labelled, else the middle of all objects), "left / right /
  front / back" (the request's robot frame: left along the robot's left, front nearest its base);
- parts: "the top drawer of the wooden cabinet", "the stove's knob": a label holding the part's
  words where perception labels parts, else the owner's keypoints in the named height band
  (top / middle / bottom third) or all of them; "the top of X" is X's top surface, the whole
  object (of a part: its owner, "the top of the drawer" is the cabinet's top).

No simulator ids are read: only names, positions and the request's centre estimates.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from rewards.vlm.errors import VLMCannotAnswer
from rewards.vlm.schema import RewardRequest

SYNONYMS = {
    "block": "cube", "brick": "cube", "dish": "plate", "saucer": "plate", "platter": "plate",
    "cupboard": "cabinet", "dresser": "cabinet", "cooktop": "stove", "burner": "stove", "hob": "stove",
    "cookie": "cookie", "biscuit": "cookie", "bottle": "bottle", "shelf": "rack",
    "mug": "mug", "cup": "mug", "pan": "pot", "tray": "tray", "bin": "basket",
    "layer": "drawer",  # LIBERO's own phrasing: "open the top layer of the drawer"
}
SOFT = {"box", "object", "thing", "item", "container", "one", "piece"}
STOP = {"the", "a", "an", "please", "robot", "it", "of", "with", "your", "that", "this",
        "and", "then", "up", "gently", "carefully", "slowly", "quickly", "now", "can", "you",
        "could", "would", "i", "want", "me", "just", "over", "there", "lightly", "finger",
        "fingers", "tip", "to", "on", "onto", "into", "in", "at", "for", "its", "which", "is",
        "located", "placed", "sitting", "lying", "standing", "currently", "s", "down"}
SELF_WORDS = {"gripper", "hand", "arm", "end", "effector", "ee", "tcp", "yourself"}
SURFACES = {"top", "surface"}  # "the top of the cabinet": a surface, not the top drawer
LEVELS = {"top": 2, "upper": 2, "middle": 1, "center": 1, "centre": 1, "bottom": 0, "lower": 0}
PARTS = {"drawer", "handle", "knob", "door", "lid", "button", "switch", "dial"}
PART_OWNERS = {"drawer": {"cabinet", "drawer", "dresser", "desk"},
               "knob": {"stove", "oven", "knob"}, "dial": {"stove", "oven"},
               "door": {"cabinet", "microwave", "oven", "fridge", "door"},
               "handle": {"cabinet", "drawer", "microwave", "door", "fridge"},
               "lid": {"pot", "box", "jar"}, "button": {"microwave", "stove"}, "switch": {"stove", "lamp"}}
SIDES = {"left", "right", "front", "back", "rear", "leftmost", "rightmost", "frontmost", "nearest",
         "farthest", "closest", "far", "near"}
CONTAINERS = {"bowl", "basket", "drawer", "mug", "pot", "bin", "box", "tray", "cabinet", "jar",
              "cup", "sink"}


def tokens(text: str) -> list[str]:
    return re.findall(r"[a-z0-9]+", text.lower().replace("_", " "))


def canon_word(w: str) -> str:
    w = w.lower()
    if len(w) > 3 and w.endswith("ies"):
        w = w[:-3] + "y"
    elif len(w) > 3 and w.endswith("es") and w[:-2].endswith(("sh", "ch", "x")):
        w = w[:-2]
    elif len(w) > 3 and w.endswith("s") and not w.endswith("ss"):
        w = w[:-1]
    if w == "cooky":  # "cookies" -> cookie
        w = "cookie"
    return SYNONYMS.get(w, w)


def label_words(label: str) -> set[str]:
    return {canon_word(w) for w in tokens(label) if not w.isdigit()}


@dataclass
class Grounded:
    """An object the phrase names, and the keypoints to use (None: all of the object's)."""

    name: str
    keypoints: list[int] | None = None
    part: str | None = None  # "drawer", "handle", "knob", ... when a part was asked for


class Scene:
    """Objects of a reward request: names in keypoint order, keypoints and centres (metres)."""

    def __init__(self, request: RewardRequest) -> None:
        self.request = request
        self.kp = np.asarray(request.keypoints, dtype=np.float64)
        self.labels = list(request.labels)
        self.objects = list(dict.fromkeys(self.labels))
        self.words = {o: label_words(o) for o in self.objects}

    def indices(self, name: str) -> list[int]:
        return [i for i, label in enumerate(self.labels) if label == name]

    def centre(self, name: str, idx: list[int] | None = None) -> np.ndarray:
        if idx is None and name in self.request.centres:
            return np.asarray(self.request.centres[name], dtype=np.float64)
        return self.kp[idx if idx is not None else self.indices(name)].mean(axis=0)

    def at(self, g: Grounded) -> np.ndarray:
        return self.centre(g.name, g.keypoints)

    def table_centre(self) -> np.ndarray:
        tables = [o for o in self.objects if "table" in self.words[o]]
        if len(tables) == 1:
            return self.centre(tables[0])
        return np.mean([self.centre(o) for o in self.objects if o not in tables], axis=0)

    def toward_robot(self, p: np.ndarray) -> np.ndarray:
        """Unit horizontal vector (3,) from ``p`` (3,) toward the robot base; the robot's backward
        where ``p`` stands over the base."""
        d = -(np.asarray(p[:2], dtype=float) - self.request.robot_base[:2])
        n = float(np.linalg.norm(d))
        return -self.request.robot_forward + 0.0 if n < 1e-6 else np.array([d[0] / n, d[1] / n, 0.0])

    def radius(self, name: str) -> float:
        idx = self.indices(name)
        return float(np.linalg.norm(self.kp[idx, :2] - self.centre(name)[:2], axis=1).max())


# verbs never name an object ("bring the gripper into contact with the cube")
VERBISH = {"touch", "tap", "reach", "poke", "press", "contact", "hit", "approach", "nudge", "go", "point",
           "put", "place", "move", "stack", "set", "drop", "bring", "carry", "transfer", "pick", "grab",
           "grasp", "lift", "take", "open", "close", "shut", "push", "slide", "pull", "turn", "switch"}


def content_words(words: list[str]) -> list[str]:
    return [w for w in words if w not in STOP and w not in VERBISH]


def match(words: list[str], scene: Scene, exclude: set[str] = frozenset()) -> list[str]:
    """Objects whose label holds every content word of ``words`` (generic nouns may go unmatched)."""
    content = [w for w in content_words(words) if w not in SELF_WORDS]
    if not content:
        return []
    scored = []
    for obj in scene.objects:
        if obj in exclude:
            continue
        ow = scene.words[obj]
        hits = [canon_word(w) in ow for w in content]
        soft = [w in SOFT or w in SIDES or w in LEVELS for w in content]
        if any(h and not s for h, s in zip(hits, soft, strict=True)) and all(h or s for h, s in zip(hits, soft, strict=True)):
            scored.append((sum(hits), obj))
    best = max((n for n, _ in scored), default=0)
    return [obj for n, obj in scored if n == best]  # "middle drawer": the label that has "middle"


# relation words that end an object's own name inside a phrase ("the bowl next to the plate")
RELATIONS = ("between", "next", "beside", "besides", "near", "nearest", "closest", "by", "on", "atop",
             "in", "inside", "at", "from", "under", "behind", "of", "farthest", "furthest",
             "which", "that", "sitting", "located", "placed", "standing", "lying")


def split_relation(words: list[str]) -> tuple[list[str], str | None, list[str]]:
    """(head words, relation word, words after it) at the first relation word after the head."""
    for i, w in enumerate(words):
        if w in RELATIONS and any(x not in STOP for x in words[:i]):
            rel, rest = w, words[i + 1:]
            # "which is on", "that sits next to", "located in": skip to the real relation
            while rest and rest[0] in ("is", "sits", "lies", "stands", "located", "placed", "sitting",
                                       "lying", "standing", "currently", "right", "just", "directly"):
                rest = rest[1:]
            if rel in ("which", "that", "sitting", "located", "placed", "standing", "lying") and rest:
                rel, rest = rest[0], rest[1:]
            if rel == "on" and rest[:2] == ["top", "of"]:
                rest = rest[2:]
            if rel in ("next", "close", "closest", "nearest") and rest[:1] == ["to"]:
                rest = rest[1:]
            return words[:i], rel, rest
    return words, None, []


def ground(words: list[str], scene: Scene, instruction: str, exclude: set[str] = frozenset()) -> Grounded:
    """The one object (or part) ``words`` names; ``VLMCannotAnswer`` says why not."""
    words = [w for w in words if w]
    head, rel, rest = split_relation(words)
    if rel == "of" and content_words(head) and set(content_words(head)) <= SURFACES:
        return _surface_of(rest, scene, instruction)
    # "the top drawer of the wooden cabinet", "the handle of the drawer"
    if rel == "of":
        return _ground_part(head, rest, scene, instruction)
    part_words = [w for w in head if canon_word(w) in PARTS]
    if part_words and not match(head, scene, exclude):
        return _ground_part(head, [], scene, instruction)
    cands = match(head, scene, exclude)
    if not cands:
        whole = match(words, scene, exclude)  # a name that holds a relation word ("wine rack")
        if len(whole) == 1:
            return Grounded(whole[0])
        named = " ".join(content_words(head)) or " ".join(words)
        raise VLMCannotAnswer(f"mock VLM: no object in the scene matches {named!r} from "
                              f"{instruction!r}; scene objects: {scene.objects}")
    if len(cands) > 1 and not any(canon_word(w) in PARTS for w in head):
        whole_objects = [o for o in cands if not scene.words[o] & PARTS]
        cands = whole_objects or cands  # "the stove" is the stove, not its knob
    if len(cands) == 1:  # "the top drawer" may name a labelled part: then it is that part
        return Grounded(cands[0], part=canon_word(part_words[0]) if part_words else None)
    exact = [o for o in cands if scene.words[o] == {canon_word(w) for w in content_words(head)}]
    sides = [w for w in head if w in SIDES]
    if rel is None and not sides and len(exact) == 1:
        return Grounded(exact[0])
    if sides:
        return Grounded(_by_side(sides[0], cands, scene))
    rest_content = content_words(rest)
    if rest_content and set(rest_content) <= SIDES | {"side", "end", "one"}:  # "on the left"
        return Grounded(_by_side(rest_content[0], cands, scene))
    if rel is None:
        raise VLMCannotAnswer(f"mock VLM: {' '.join(content_words(head))!r} in {instruction!r} is "
                              f"ambiguous: it could be any of {cands}; name it by a relation "
                              "('next to the plate', 'between A and B', 'on the stove')")
    return Grounded(_by_relation(rel, rest, cands, scene, instruction))


def _by_side(side: str, cands: list[str], scene: Scene) -> str:
    """The candidate farthest to the robot's left / right, or nearest / farthest from its base."""
    c = {o: scene.centre(o) for o in cands}
    left, base = scene.request.robot_left, np.asarray(scene.request.robot_base)
    if side in ("left", "leftmost"):
        return max(cands, key=lambda o: float(c[o] @ left))
    if side in ("right", "rightmost"):
        return min(cands, key=lambda o: float(c[o] @ left))
    if side in ("front", "frontmost", "nearest", "closest", "near"):
        return min(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - base[:2])))
    return max(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - base[:2])))


def _by_relation(rel: str, rest: list[str], cands: list[str], scene: Scene, instruction: str) -> str:
    c = {o: scene.centre(o) for o in cands}
    others = set(cands)
    if rel == "between":
        if "and" not in rest:
            raise VLMCannotAnswer(f"mock VLM: 'between' in {instruction!r} needs two objects ('between A and B')")
        k = rest.index("and")
        a = scene.at(ground(rest[:k], scene, instruction, others))
        b = scene.at(ground(rest[k + 1:], scene, instruction, others))
        mid = (a + b) / 2
        return min(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - mid[:2])))
    if rel in ("from", "at") or (rel in ("in", "on") and _is_table_centre(rest)):
        if _is_table_centre(rest) or not rest:
            mid = scene.table_centre()
            return min(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - mid[:2])))
        ref = scene.at(ground(rest, scene, instruction, others))
        return min(cands, key=lambda o: float(np.linalg.norm(c[o] - ref)))
    if rel in ("farthest", "furthest"):
        rest = rest[1:] if rest[:1] == ["from"] else rest
        ref = scene.at(ground(rest, scene, instruction, others))
        return max(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - ref[:2])))
    target = ground(rest, scene, instruction, others)
    ref = scene.at(target)
    if rel in ("on", "atop"):
        above = [o for o in cands if c[o][2] > ref[2] + 0.005] or cands
        return min(above, key=lambda o: float(np.linalg.norm(c[o][:2] - ref[:2])))
    if rel in ("in", "inside"):
        return min(cands, key=lambda o: float(np.linalg.norm(c[o] - ref)))
    if rel in ("under", "behind"):
        raise VLMCannotAnswer(f"mock VLM: the relation {rel!r} in {instruction!r} is not understood; "
                              "it understands between, next to, near, on, in, from the table centre, "
                              "left/right/front/back")
    # next / beside / near / by / closest / nearest
    return min(cands, key=lambda o: float(np.linalg.norm(c[o][:2] - ref[:2])))


def _is_table_centre(words: list[str]) -> bool:
    w = set(words)
    return bool(w & {"center", "centre", "middle"}) and (not w - {"the", "table", "center", "centre",
                                                                   "middle", "of"})


def _surface_of(words: list[str], scene: Scene, instruction: str) -> Grounded:
    """"The top of X": X's top surface, so the whole object X; when ``words`` name parts of
    one object ("the drawer": the cabinet's three handles) that object."""
    owners = {owner_of(o, scene) or o for o in match(words, scene)}
    if len(owners) == 1:
        return Grounded(owners.pop())
    return ground(words, scene, instruction)


def owner_of(name: str, scene: Scene) -> str | None:
    """The whole object a labelled part belongs to ("wooden cabinet top drawer handle" ->
    "wooden cabinet"): the label without part words whose words the part's label holds, the
    longest such; None when ``name`` is no part label or no owner is in the scene."""
    words = scene.words[name]
    if not words & PARTS:
        return None
    owners = [o for o in scene.objects if o != name and not scene.words[o] & PARTS and scene.words[o] <= words]
    return max(owners, key=lambda o: len(scene.words[o]), default=None)


def _ground_part(part: list[str], owner: list[str], scene: Scene, instruction: str) -> Grounded:
    """A part ("top drawer", "knob") of ``owner`` (words; empty: any object that has it)."""
    pwords = [w for w in content_words(part) if w not in LEVELS]
    noun = next((canon_word(w) for w in pwords if canon_word(w) in PARTS), None)
    level = next((LEVELS[w] for w in part if w in LEVELS), None)
    labelled = match(content_words(part) + content_words(owner), scene)
    if not labelled and noun is not None:
        labelled = match(pwords + content_words(owner), scene)
    if len(labelled) > 1 and level is not None:
        labelled = [o for o in labelled if any(w in scene.words[o] for w in LEVELS if LEVELS[w] == level)] or labelled
    if len(labelled) > 1:
        handles = [o for o in labelled if "handle" in scene.words[o] or "knob" in scene.words[o]]
        labelled = handles or labelled
    if len(labelled) == 1:
        return Grounded(labelled[0], part=noun)
    if len(labelled) > 1:
        raise VLMCannotAnswer(f"mock VLM: {' '.join(part + owner)!r} in {instruction!r} could be any of {labelled}")
    owner_words = content_words(owner) or [w for w in content_words(part) if canon_word(w) not in PARTS
                                           and w not in LEVELS]
    owners = match(owner_words, scene) if owner_words else []
    if not owner_words:  # "the drawer", "the knob": the one object that has such parts
        kinds = PART_OWNERS.get(noun or "", set().union(*PART_OWNERS.values()))
        owners = [o for o in scene.objects if scene.words[o] & kinds and not scene.words[o] & PARTS]
    if len(owners) != 1:
        raise VLMCannotAnswer(f"mock VLM: cannot tell whose {noun or 'part'} {' '.join(part + owner)!r} "
                              f"in {instruction!r} means; scene objects: {scene.objects}")
    name = owners[0]
    idx = scene.indices(name)
    if level is not None and len(idx) >= 3:
        z = scene.kp[idx, 2]
        lo, hi = float(z.min()), float(z.max())
        band = [(lo + (hi - lo) * k / 3, lo + (hi - lo) * (k + 1) / 3) for k in range(3)][level]
        sel = [i for i in idx if band[0] - 1e-9 <= scene.kp[i, 2] <= band[1] + 1e-9]
        idx = sel or idx
    return Grounded(name, idx if idx != scene.indices(name) else None, part=noun)

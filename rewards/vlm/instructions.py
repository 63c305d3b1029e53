"""Reading the two instruction families the mock VLM understands, against the scene's objects.

- touch: a touch verb (touch, tap, reach, poke, press, contact, hit, approach, go/move to)
  followed by an object: "tap the red block", "reach for the blue cube".
- place: a moving verb (put, place, move, stack, set, drop, bring, carry, transfer, pick up
  ... and put) with an object, a destination preposition (on, onto, on top of, atop, in, into,
  over, to) and a second object: "stack the red cube on top of the blue cube".

Object phrases match scene object names by words, with synonyms (block = cube, dish = plate):
a phrase names an object when all its content words are among the object's words.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from rewards.vlm.errors import VLMCannotAnswer

TOUCH_VERBS = {"touch", "tap", "reach", "poke", "press", "contact", "hit", "approach", "nudge",
               "go", "move", "point"}
PLACE_VERBS = {"put", "place", "move", "stack", "set", "drop", "bring", "carry", "transfer",
               "pick", "lay", "position", "deposit", "lift", "take"}
# destination prepositions, longest first so "on top of" wins over "on"
DEST_PREPS = [("on", "top", "of"), ("onto",), ("atop",), ("into",), ("onto", "the", "top", "of"),
              ("on",), ("in",), ("inside",), ("over",), ("to",), ("toward",), ("towards",)]
DEST_PREPS.sort(key=len, reverse=True)
LEAD_PREPS = {"to", "for", "at", "toward", "towards", "on", "onto", "up"}
STOP = {"the", "a", "an", "please", "robot", "it", "of", "with", "your", "that", "this", "one",
        "and", "then", "up", "gently", "carefully", "slowly", "quickly", "object", "thing", "now",
        "can", "you", "could", "would", "i", "want", "me", "just", "over", "there",
        "lightly", "finger", "fingers", "tip", "top", "to", "on", "onto", "into", "in", "at", "for"}
SELF_WORDS = {"gripper", "hand", "arm", "end", "effector", "ee", "tcp", "yourself"}
SYNONYMS = {"block": "cube", "blocks": "cube", "cubes": "cube", "box": "cube", "brick": "cube",
            "dish": "plate", "plates": "plate", "saucer": "plate", "platter": "plate"}
VERB_WORDS = TOUCH_VERBS | PLACE_VERBS | {"grab", "grasp", "pickup", "reaching"}


@dataclass(frozen=True)
class ParsedInstruction:
    """family: "touch" or "place"; target: object to touch or move; destination: place target."""

    family: str
    target: str
    destination: str | None = None


def tokens(text: str) -> list[str]:
    return re.findall(r"[a-z0-9]+", text.lower())


def canon(words: list[str]) -> list[str]:
    """Content words with synonyms mapped (``["red", "block"]`` -> ``["red", "cube"]``)."""
    return [SYNONYMS.get(w, w) for w in words if w not in STOP]


def resolve_object(words: list[str], objects: list[str], instruction: str) -> str:
    """The one scene object whose name holds all content words of ``words``."""
    content = [w for w in canon(words) if w not in VERB_WORDS and w not in SELF_WORDS]
    if not content:
        raise VLMCannotAnswer(f"mock VLM: no object named in {instruction!r}; scene objects: {objects}")
    matches = [o for o in objects if set(content) <= set(canon(tokens(o)))]
    if len(matches) > 1:
        exact = [o for o in matches if set(canon(tokens(o))) == set(content)]
        if len(exact) == 1:
            return exact[0]
        raise VLMCannotAnswer(f"mock VLM: {' '.join(content)!r} in {instruction!r} is ambiguous: "
                              f"it could be any of {matches}")
    if not matches:
        raise VLMCannotAnswer(f"mock VLM: no object in the scene matches {' '.join(content)!r} from "
                              f"{instruction!r}; scene objects: {objects}")
    return matches[0]


def _find_prep(words: list[str], start: int) -> tuple[int, int] | None:
    """(index, length) of the first destination preposition at or after ``start``."""
    for i in range(start, len(words)):
        for prep in DEST_PREPS:
            if tuple(words[i:i + len(prep)]) == prep:
                return i, len(prep)
    return None


def _is_self(words: list[str]) -> bool:
    content = [w for w in canon(words) if w not in VERB_WORDS]
    return not content or set(content) <= SELF_WORDS


def parse_instruction(instruction: str, objects: list[str]) -> ParsedInstruction:
    """Classify ``instruction`` and name its objects among ``objects``; ``VLMCannotAnswer``
    says what is supported when it is neither family or names no (unique) scene object."""
    words = tokens(instruction)
    verb_at = next((i for i, w in enumerate(words) if w in TOUCH_VERBS | PLACE_VERBS), None)
    if verb_at is None:
        raise VLMCannotAnswer(
            f"mock VLM understands touch instructions (touch/tap/reach/poke ... the red cube) and "
            f"pick-and-place instructions (put/place/move/stack ... the red cube on the green "
            f"plate); {instruction!r} is neither. Use --vlm openai for other instructions."
        )
    verb = words[verb_at]
    if verb in PLACE_VERBS:
        found = _find_prep(words, verb_at + 1)
        if found is not None:
            at, length = found
            moved, dest = words[verb_at + 1:at], words[at + length:]
            if _is_self(moved):  # "move (the gripper) to the red cube" is a touch
                return ParsedInstruction("touch", resolve_object(dest, objects, instruction))
            target = resolve_object(moved, objects, instruction)
            destination = resolve_object(dest, objects, instruction)
            if target == destination:
                raise VLMCannotAnswer(f"mock VLM: {instruction!r} puts {target!r} on itself")
            return ParsedInstruction("place", target, destination)
        if verb not in TOUCH_VERBS:
            raise VLMCannotAnswer(f"mock VLM: {instruction!r} says what to move but not where "
                                  "(expected '... on/onto/into <object>')")
    rest = words[verb_at + 1:]
    while rest and rest[0] in LEAD_PREPS:
        rest = rest[1:]
    cut = next((i for i, w in enumerate(rest) if w in LEAD_PREPS | {"in", "into", "onto"}), len(rest))
    return ParsedInstruction("touch", resolve_object(rest[:cut], objects, instruction))

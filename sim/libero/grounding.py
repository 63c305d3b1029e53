"""Which object an instruction's relational phrase names, from object centre estimates.

LIBERO's spatial instructions name one of two identical black bowls by a relation to other
objects: "the black bowl between the plate and the ramekin", "next to the cookie box", "on
the stove", "in the top drawer of the wooden cabinet", "from table center". ``resolve`` reads
that phrase and picks the candidate from centre estimates ``{name: (3,) world metres}`` — the
output of perception (keypoints grouped by label) or, for the world's own check, simulator
poses. It never looks at simulator ids, so the same call grounds a VLM request.

Relations (xy distances on the table plane unless said):

- ``between the A and the B``: closest to the midpoint of A and B, measured across and along
  the segment (a candidate beyond either end is penalised);
- ``next to the A``: closest to A among candidates not stacked on A;
- ``on the A`` / ``on top of the A``: above A (higher centre) and closest to A in xy;
- ``in the [top|middle|bottom] drawer of the A``: closest to A in xy among candidates not on
  top of A (lower than A's top candidate); "top" prefers the highest such, "bottom" the lowest;
- ``from [the] table center`` / ``at the center``: closest to ``table_center``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

STACK_XY = 0.05          # a candidate this close (xy) to an object and above it is "on" it [m]

class GroundingError(ValueError):
    """The phrase names no relation this module reads, or an object that is not in the scene."""


def _match(phrase: str, names: list[str]) -> str:
    """Best object name for a noun phrase ("the wooden cabinet" -> "wooden cabinet")."""
    phrase = re.sub(r"^(the|a|an)\s+", "", phrase.strip())
    exact = [n for n in names if n == phrase]
    if exact:
        return exact[0]
    hits = [n for n in names if phrase in n or n in phrase]
    if not hits:
        words = set(phrase.split())
        scored = sorted(((len(words & set(n.split())), n) for n in names), reverse=True)
        if not scored or scored[0][0] == 0:
            raise GroundingError(f"no object matches {phrase!r}; objects: {sorted(names)}")
        return scored[0][1]
    return min(hits, key=len)


def referring_phrase(instruction: str, category: str = "black bowl") -> str:
    """The words after "the <category>" up to "and place/put …" (lower case)."""
    text = instruction.lower().strip().rstrip(".")
    i = text.find(category)
    if i < 0:
        raise GroundingError(f"the instruction {instruction!r} does not mention {category!r}")
    rest = text[i + len(category):]
    rest = re.split(r"\s+and\s+(?:place|put|move|set|drop)\b", rest)[0]
    return rest.strip()


def resolve(instruction: str, centres: Mapping[str, np.ndarray], category: str = "black bowl",
            table_center: np.ndarray | None = None) -> str:
    """The candidate (an object whose name starts with ``category``) the instruction names."""
    cands = [n for n in centres if n.startswith(category)]
    if not cands:
        raise GroundingError(f"no {category!r} among {sorted(centres)}")
    others = [n for n in centres if not n.startswith(category)]
    P = {n: np.asarray(v, dtype=float) for n, v in centres.items()}
    phrase = referring_phrase(instruction, category)
    if len(cands) == 1 or not phrase:
        return cands[0] if len(cands) == 1 else _fail(phrase, instruction)
    m = re.match(r"(?P<rel>between|next to|on top of|on|in the (?:(?P<which>top|middle|bottom) )?drawer of"
                 r"|from|at)\s+(?P<rest>.+)", phrase)
    if m is None:
        _fail(phrase, instruction)
    rel, rest = m.group("rel"), m.group("rest")

    def xy(n):
        return P[n][:2]

    if rel == "between":
        parts = re.split(r"\s+and\s+", rest, maxsplit=1)
        if len(parts) != 2:
            _fail(phrase, instruction)
        a, b = _match(parts[0], others), _match(parts[1], others)
        pa, pb = xy(a), xy(b)
        seg = pb - pa
        L = max(float(np.linalg.norm(seg)), 1e-6)
        u = seg / L

        def cost(n):
            d = xy(n) - pa
            t = float(d @ u)
            across = abs(float(d[0] * u[1] - d[1] * u[0]))
            outside = max(0.0, -t) + max(0.0, t - L)
            return across + 2.0 * outside + 0.5 * abs(t - L / 2)

        return min(cands, key=cost)
    if rel in ("from", "at"):
        if not re.search(r"cent(er|re)", rest):
            _fail(phrase, instruction)
        c = np.zeros(2) if table_center is None else np.asarray(table_center, dtype=float)[:2]
        return min(cands, key=lambda n: float(np.linalg.norm(xy(n) - c)))
    ref = _match(rest, others)
    d_ref = {n: float(np.linalg.norm(xy(n) - xy(ref))) for n in cands}
    stacked = {n: d_ref[n] < STACK_XY and P[n][2] > P[ref][2] for n in cands}
    if rel in ("on", "on top of"):
        above = [n for n in cands if P[n][2] > P[ref][2]] or cands
        return min(above, key=lambda n: d_ref[n])
    if rel == "next to":
        free = [n for n in cands if not stacked[n]] or cands
        return min(free, key=lambda n: d_ref[n])
    # in the ... drawer of ref: near ref in xy, not the one on its top
    near = sorted(cands, key=lambda n: d_ref[n])[:2]
    if len(near) > 1 and abs(d_ref[near[0]] - d_ref[near[1]]) < 0.15:
        highest = max(near, key=lambda n: P[n][2])
        inside = [n for n in near if n != highest] or near
        return inside[0] if m.group("which") != "bottom" else min(inside, key=lambda n: P[n][2])
    return near[0]


def _fail(phrase: str, instruction: str):
    raise GroundingError(f"cannot read the relation {phrase!r} in {instruction!r}; known: between "
                         "the A and the B, next to the A, on (top of) the A, in the top drawer of "
                         "the A, from table center")

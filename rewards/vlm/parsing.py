"""Reading model replies: the reward program's code, its stage descriptions, stage decisions.

Nothing here runs the code: extraction is text processing, and the result goes to the sandbox
(``rewards.compile_program``) like any other untrusted source.
"""

from __future__ import annotations

import ast
import logging
import re

from rewards.vlm.errors import NoCodeFound, StageReplyUnreadable
from rewards.vlm.schema import StageDecision

logger = logging.getLogger(__name__)

# An opening fence at a line start (``` or ~~~, optional language tag), its body, and the
# closing fence of the same kind at a line start, or the end of the reply (truncated answers).
_FENCE = re.compile(
    r"^[ \t]*(?P<fence>```|~~~)[ \t]*(?P<lang>[A-Za-z0-9_+.-]*)[^\n]*\n(?P<body>.*?)"
    r"(?:^[ \t]*(?P=fence)[ \t]*$|\Z)",
    re.S | re.M,
)
_PYTHON_TAGS = {"python", "py", "python3", "py3", "torch", "pytorch"}
_STAGE_DEF = re.compile(r"^\s*def\s+(stage\d+_guidance)\s*\(", re.M)
_CODE_START = re.compile(r"^(#|num_stages\b|def\s|[A-Za-z_][A-Za-z0-9_]*\s*=)")
_BARE_IMPORT_TORCH = re.compile(r"^([ \t]*)import[ \t]+torch[ \t]*(#.*)?$", re.M)
_STAGE_COMMENT = re.compile(r"^\s*#+\s*\**\s*stage\s*(\d+)\s*\**\s*[:.)\-–]\s*(.+?)\s*$", re.I | re.M)


def extract_code(reply: str) -> str:
    """The reward program inside a model reply.

    Preference: fenced blocks tagged as Python over untagged ones; among them the blocks that
    define ``stageN_guidance`` functions; if several such blocks define *different* stage
    functions (an answer split over blocks) they are joined in order, else the longest (the
    first on ties) is taken. Without fences, the reply from its first code-like line is taken
    (trailing prose trimmed while it does not parse). A lone ``import torch`` line is blanked
    into a comment (torch is provided; line numbers stay). Raises ``NoCodeFound``.
    """
    text = (reply or "").replace("\r\n", "\n").replace("\r", "\n")
    blocks = [(m.group("lang").lower(), m.group("body")) for m in _FENCE.finditer(text)]
    code = _pick_block(blocks) if blocks else None
    if code is None:
        code = _bare_code(text)
    if code is None or not code.strip():
        raise NoCodeFound(
            "the reply holds no ```python code block and no stageN_guidance function; answer "
            "with one ```python block holding num_stages and the stage functions"
        )
    code = _BARE_IMPORT_TORCH.sub(r"\1# import torch removed: torch is provided", code)
    return code.strip("\n") + "\n"


def _pick_block(blocks: list[tuple[str, str]]) -> str | None:
    tagged = [body for lang, body in blocks if lang in _PYTHON_TAGS]
    untagged = [body for lang, body in blocks if lang == ""]
    for group in (tagged, untagged):
        with_stages = [b for b in group if _STAGE_DEF.search(b)]
        if not with_stages:
            continue
        if len(with_stages) > 1:
            names = [tuple(_STAGE_DEF.findall(b)) for b in with_stages]
            flat = [n for ns in names for n in ns]
            if len(set(flat)) == len(flat):  # disjoint stage functions: one answer in pieces
                prefix = [b for b in group if "num_stages" in b and b not in with_stages]
                return "\n".join(prefix + with_stages)
        return max(with_stages, key=len)  # max keeps the first of equal lengths
    return None


def _bare_code(text: str) -> str | None:
    if not _STAGE_DEF.search(text):
        return None
    lines = text.split("\n")
    start = next(i for i, line in enumerate(lines) if _CODE_START.match(line) or _STAGE_DEF.match(line))
    first_def = next(i for i, line in enumerate(lines) if _STAGE_DEF.match(line))
    start = min(start, first_def)
    body = lines[start:]
    for end in range(len(body), 0, -1):  # trim trailing prose until it parses
        candidate = "\n".join(body[:end])
        if not _STAGE_DEF.search(candidate):
            break
        try:
            ast.parse(candidate)
        except SyntaxError:
            continue
        return candidate
    return "\n".join(body)  # let the sandbox report the syntax error with its line


def parse_stage_descriptions(source: str, num_stages: int) -> list[str]:
    """``# Stage N: text`` comments -> ``num_stages`` descriptions (a plain name where missing)."""
    found: dict[int, str] = {}
    for m in _STAGE_COMMENT.finditer(source):
        n, text = int(m.group(1)), m.group(2).strip().strip("[]\"'`* ").strip()
        if 1 <= n <= num_stages and text and n not in found:
            found[n] = text
    missing = [n for n in range(1, num_stages + 1) if n not in found]
    if missing:
        logger.info("reward program lacks '# Stage N:' comments for stage(s) %s", missing)
    return [found.get(n, f"stage {n}") for n in range(1, num_stages + 1)]


_STAGE_LINE = re.compile(r"^[\s>*`#-]*stage\**\s*[:=#]?\s*\**\s*(-?\d+)\b", re.I | re.M)
_GUIDANCE_LINE = re.compile(r"^[\s>*`#-]*guidance\**\s*[:=]?\s*\**\s*(yes|no|on|off|true|false)\b", re.I | re.M)
_DECISION_LINE = re.compile(r"^[\s>*`#-]*(?:decision|action)\**\s*[:=]?\s*\**\s*(advance|maintain|reinforce)\b",
                            re.I | re.M)
_EVIDENCE_LINE = re.compile(r"^[\s>*`#-]*evidence\**\s*[:=]?\s*\**\s*(.+)$", re.I | re.M)


def _json_stage_text(text: str) -> str:
    """A JSON stage decision (``{"stage": 2, "guidance": "yes", ...}``) as the four text lines;
    any other text unchanged."""
    import json

    body = text.strip()
    if body.startswith("```"):
        body = body.strip("`").removeprefix("json").strip()
    if not body.startswith("{"):
        return text
    try:
        obj = json.loads(body)
    except json.JSONDecodeError:
        return text
    if not isinstance(obj, dict) or "stage" not in obj:
        return text
    guidance = obj.get("guidance")
    if isinstance(guidance, bool):
        guidance = "yes" if guidance else "no"
    lines = [f"stage {obj['stage']}"]
    if guidance is not None:
        lines.append(f"guidance: {guidance}")
    if obj.get("decision"):
        lines.append(f"decision: {obj['decision']}")
    if obj.get("evidence"):
        lines.append(f"evidence: {' '.join(str(obj['evidence']).split())}")
    return "\n".join(lines)


def parse_stage_decision(reply: str, current_stage: int, num_stages: int, trigger: str) -> StageDecision:
    """Read ``stage N`` / ``guidance: yes|no`` / optional ``decision: ...`` / ``evidence: ...``
    (or the same keys as one JSON object).

    ``stage 0`` means every stage is done: the decision keeps the last stage with guidance off
    and ``done=True``. The action follows from the stage number (later: advance, earlier:
    reinforce); on the same stage it is the stated decision, or, when none is given,
    reinforce after a ``reward_low`` trigger and maintain otherwise. Raises
    ``StageReplyUnreadable`` with what was wrong.
    """
    text = _json_stage_text((reply or "").replace("\r\n", "\n"))
    stage_m = _STAGE_LINE.search(text)
    guide_m = _GUIDANCE_LINE.search(text)
    if stage_m is None:
        raise StageReplyUnreadable("no 'stage N' line")
    if guide_m is None:
        raise StageReplyUnreadable("no 'guidance: yes' or 'guidance: no' line")
    stage = int(stage_m.group(1))
    if not 0 <= stage <= num_stages:
        raise StageReplyUnreadable(f"stage {stage} does not exist; answer 0 (all done) or 1..{num_stages}")
    guidance = guide_m.group(1).lower() in ("yes", "on", "true")
    decision_m = _DECISION_LINE.search(text)
    stated = decision_m.group(1).lower() if decision_m else None
    evidence_m = _EVIDENCE_LINE.search(text)
    evidence = evidence_m.group(1).strip() if evidence_m else ""
    if stage == 0:
        return StageDecision("advance" if current_stage < num_stages else "maintain", num_stages,
                             False, raw=reply, done=True, evidence=evidence)
    if stage > current_stage:
        action = "advance"
    elif stage < current_stage:
        action = "reinforce"
    elif stated in ("maintain", "reinforce"):
        action = stated
    else:
        action = "reinforce" if trigger in ("reward_low", "object_lost") else "maintain"
    if stated is not None and stated != action:
        logger.debug("stage reply says %r but stage %d vs current %d means %r", stated, stage,
                     current_stage, action)
    return StageDecision(action, stage, guidance, raw=reply, evidence=evidence)

"""The rejection type shared by every sandbox layer (kept import-light for the worker)."""

from __future__ import annotations

REASONS = ("syntax", "structure", "forbidden", "resource", "contract", "runtime")


class ProgramRejected(Exception):
    """A reward program failed validation.

    ``reason`` is one of REASONS: ``syntax``; ``structure`` (missing/extra stage functions,
    wrong signature, bad top level); ``forbidden`` (name, attribute, node, call or traced op
    outside the allowlist); ``resource`` (time, memory, size); ``contract`` (not a scalar, not
    finite, no gradient, not deterministic, mixes particles, wrong type); ``runtime`` (raised
    while probing). ``message`` says what was wrong and how to fix it and starts with
    "line L, column C: " when the place is known; ``line`` (1-based) and ``col`` (1-based) give
    it as numbers, else None. ``stage`` is the stage number concerned, or None. ``detail`` is a
    short traceback for runtime failures (the lines of the program that raised), else None.
    """

    def __init__(self, reason: str, message: str, *, line: int | None = None,
                 col: int | None = None, stage: int | None = None, detail: str | None = None):
        if reason not in REASONS:
            raise ValueError(f"unknown rejection reason {reason!r}; choose from {REASONS}")
        super().__init__(f"{reason}: {message}")
        self.reason = reason
        self.message = message
        self.line = line
        self.col = col
        self.stage = stage
        self.detail = detail

    def to_dict(self) -> dict:
        """Plain-data form (for recordings, the worker protocol and repair prompts)."""
        return {"reason": self.reason, "message": self.message, "line": self.line,
                "col": self.col, "stage": self.stage, "detail": self.detail}

    @classmethod
    def from_dict(cls, data: dict) -> ProgramRejected:
        return cls(str(data["reason"]), str(data["message"]), line=data.get("line"),
                   col=data.get("col"), stage=data.get("stage"), detail=data.get("detail"))

    def __reduce__(self):  # keep pickling/copying working with keyword-only fields
        return (_rebuild, (self.to_dict(),))


def _rebuild(data: dict) -> ProgramRejected:
    return ProgramRejected.from_dict(data)

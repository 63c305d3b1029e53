"""Errors raised by the VLM layer; all derive from ``VLMError``.

``RewardGenerationFailed`` is the one the episode runner catches: no usable reward program came
out of the model, so the episode runs unsteered (the runner logs this and records it).
"""

from __future__ import annotations


class VLMError(RuntimeError):
    """Base class: something went wrong talking to a vision-language model."""


class VLMConfigError(VLMError, ValueError):
    """The backend is set up wrongly (package missing, unknown model, bad key): fix the config."""


class VLMRequestError(VLMError):
    """The model could not be reached or kept failing after the configured retries."""


class VLMCannotAnswer(VLMError):
    """A backend knows it cannot answer this request (e.g. the mock and an unknown instruction)."""


class ReplayMiss(VLMError, KeyError):
    """The replay recording holds no reply for this request."""

    def __init__(self, request_hash: str, kind: str, source: str, known: int) -> None:
        self.request_hash = request_hash
        super().__init__(
            f"replay: no recorded {kind} reply for request {request_hash} in {source} "
            f"({known} recorded exchange(s)); the prompt, image or keypoints differ from the "
            "recorded episode. Re-record with --vlm mock|openai, or replay the episode that "
            "produced this transcript."
        )

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class NoCodeFound(VLMError, ValueError):
    """A reply holds no Python code that could be a reward program."""


class StageReplyUnreadable(VLMError, ValueError):
    """A stage-switch reply does not follow the ``stage N / guidance: yes|no`` format."""


class RewardGenerationFailed(VLMError):
    """No accepted reward program after the repair loop; run the episode unsteered.

    ``attempts`` holds one ``(reason, message)`` pair per try, in order; reason is a sandbox
    reason (``ProgramRejected.reason``) or ``format`` (the reply held no program).
    """

    def __init__(self, instruction: str, attempts: list[tuple[str, str]], detail: str = "") -> None:
        self.instruction = instruction
        self.attempts = list(attempts)
        tries = "; ".join(f"try {i + 1}: {r}: {m}" for i, (r, m) in enumerate(self.attempts))
        text = f"no usable reward program for {instruction!r}"
        if detail:
            text += f": {detail}"
        if tries:
            text += f" ({tries})"
        super().__init__(text)


class StageQueryFailed(VLMError):
    """No readable stage decision after the allowed tries; keep the current stage."""

"""``VLMClient``: the backend-independent part of talking to a vision-language model.

A backend implements one method, ``_complete(query) -> reply text``, for a conversation of
``Message``s (``query.request`` carries the structured request for backends that read it, such
as the mock). Everything else lives here, the same for every backend:

- prompt rendering from ``prompts/``;
- the reply cache (by request hash, backend, model and sampling options) and the transcript;
- the repair loop for reward programs: extract the code, compile it in the sandbox
  (``rewards.compile_program``), and on rejection send the reason, line and short message back,
  at most ``cfg.max_repairs`` answers, then ``RewardGenerationFailed``;
- reward specs (``cfg.answer == "spec"``): the reply's JSON is validated against the
  published schema and the scene, compiled by trusted code (``rewards.vlm.spec``) into source,
  and that source goes through the same sandbox; an invalid spec is sent back like a rejected
  program;
- stage queries: render, ask, parse ``stage N / guidance`` or the same as JSON (re-asking on
  unreadable replies);
- the per-episode time budget (``cfg.time_budget_s``, reset by ``new_transcript``) and a
  "waiting for the VLM (N s)..." log line every ``cfg.wait_notice_s`` while a request runs.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from rewards.vlm.cache import ReplyCache
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import (
    NoCodeFound,
    RewardGenerationFailed,
    StageQueryFailed,
    StageReplyUnreadable,
    VLMCannotAnswer,
    VLMRequestError,
)
from rewards.vlm.hashing import cache_key, image_sha, request_hash
from rewards.vlm.parsing import extract_code, parse_stage_decision, parse_stage_descriptions
from rewards.vlm.prompting import (
    render_repair,
    render_reward_prompt,
    render_spec_prompt,
    render_spec_repair,
    render_stage_prompt,
    render_stage_repair,
)
from rewards.vlm.schema import Message, RewardRequest, RewardResponse, StageDecision, StageRequest
from rewards.vlm.transcript import Exchange, Transcript

logger = logging.getLogger(__name__)


@dataclass
class Query:
    """One conversation to answer.

    kind: "reward", "repair", "stage" or "stage_repair".
    messages: the whole conversation so far, the last one from the user.
    request: the ``RewardRequest`` or ``StageRequest`` it was rendered from.
    request_hash: content hash of ``kind`` and ``messages`` (``hashing.request_hash``).
    response_schema: ``(name, JSON Schema)`` the answer must follow (spec mode), or None;
        backends that can constrain decoding pass it to the server.
    timeout_s: seconds this request may take (``cfg.timeout_s``, less when the episode's time
        budget has less left), or None.
    """

    kind: str
    messages: list[Message]
    request: RewardRequest | StageRequest
    request_hash: str
    response_schema: tuple[str, dict[str, Any]] | None = None
    timeout_s: float | None = None


class VLMClient:
    """Base class of the backends; see the module docstring. Subclasses set ``name``."""

    name = "base"
    default_model = ""
    cacheable = True  # replies may be served from / stored in cfg.cache_dir

    def __init__(self, cfg: VLMConfig) -> None:
        self.cfg = cfg
        self.model = cfg.model or self.default_model
        self.transcript = Transcript()
        self.cache = ReplyCache(cfg.cache_dir) if cfg.cache_dir else None
        self.calls = 0  # answers produced by the backend itself (not from the cache)
        self.episode_wait_s = 0.0  # seconds spent waiting for the backend since new_transcript()
        self._listeners: list[Callable[[dict[str, Any]], None]] = []
        self.pool = None  # the rewards.pool.WorkerPool programs are checked on; None = the default

    # ---- what a backend implements -------------------------------------------------------
    def _complete(self, query: Query) -> str:
        raise NotImplementedError(f"{type(self).__name__} must implement _complete(query) -> str")

    # ---- transcript ----------------------------------------------------------------------
    def add_listener(self, fn: Callable[[dict[str, Any]], None]) -> None:
        """Call ``fn(exchange_dict)`` for every exchange (e.g. ``EpisodeRecorder.add_vlm``)."""
        self._listeners.append(fn)

    def new_transcript(self) -> Transcript:
        """Start an empty transcript (e.g. per episode) and return the finished one; the
        episode's VLM time budget starts again."""
        done, self.transcript = self.transcript, Transcript()
        self.episode_wait_s = 0.0
        return done

    def _record(self, exchange: Exchange) -> None:
        self.transcript.add(exchange)
        if self.cfg.record_to:
            Transcript.append_line(self.cfg.record_to, exchange)
        for fn in self._listeners:
            fn(exchange.to_dict())

    # ---- one request ---------------------------------------------------------------------
    def _options(self) -> dict[str, Any]:
        return {"temperature": self.cfg.temperature, "max_tokens": self.cfg.max_tokens}

    def _timed_complete(self, query: Query) -> str:
        """``_complete`` under the episode's time budget, logging while it waits."""
        budget = self.cfg.time_budget_s
        if budget is not None:
            left = budget - self.episode_wait_s
            if left <= 0:
                raise VLMRequestError(
                    f"the VLM time budget of this episode ({budget:g} s, vlm.time_budget_s) is spent; "
                    "no more requests are sent this episode")
            query.timeout_s = min(self.cfg.timeout_s, left)
        else:
            query.timeout_s = self.cfg.timeout_s
        done = threading.Event()
        start = time.monotonic()

        def notice() -> None:
            every = self.cfg.wait_notice_s
            while not done.wait(every):
                logger.info("waiting for the VLM (%d s)... %s %s request to %s", round(time.monotonic() - start),
                            self.name, query.kind, self.model or "(default model)")

        ticker = threading.Thread(target=notice, name="vlm-wait-notice", daemon=True)
        ticker.start()
        try:
            return self._complete(query)
        finally:
            done.set()
            self.episode_wait_s += time.monotonic() - start

    def _ask(self, kind: str, messages: list[Message], request: RewardRequest | StageRequest,
             response_schema: tuple[str, dict[str, Any]] | None = None) -> tuple[str, Exchange]:
        """Reply to ``messages`` through the cache; the exchange is returned unrecorded so the
        caller can add the program and verdict first."""
        rh = request_hash(kind, messages)
        key = cache_key(rh, self.name, self.model, self._options())
        use_cache = self.cache is not None and self.cacheable
        reply = self.cache.get(key) if use_cache else None
        cached = reply is not None
        if reply is None:
            reply = self._timed_complete(Query(kind, messages, request, rh, response_schema))
            if not isinstance(reply, str):
                raise TypeError(f"{type(self).__name__}._complete returned {type(reply).__name__}, not str")
            self.calls += 1
            if use_cache:
                self.cache.put(key, reply, request_hash=rh, backend=self.name, model=self.model, kind=kind)
        shas = [image_sha(im) for m in messages for im in m.images]
        exchange = Exchange(kind=kind, request_hash=rh, prompt=messages[-1].text, reply=reply,
                            image_sha=shas, backend=self.name, model=self.model, cached=cached)
        logger.debug("%s %s request %s (%s)", self.name, kind, rh, "cached" if cached else "asked")
        return reply, exchange

    # ---- reward programs -----------------------------------------------------------------
    def generate_rewards(self, request: RewardRequest) -> RewardResponse:
        """Ask for a reward program and repair it until the sandbox accepts it.

        Raises ``RewardGenerationFailed`` (catch it to run the episode unsteered) after
        ``cfg.max_repairs`` rejected answers, when the backend cannot answer this instruction,
        or when the model stays unreachable; configuration errors (``VLMConfigError``) propagate.
        """
        from rewards import ProgramRejected, compile_program  # the sandbox; imported late
        from rewards.vlm.spec import SpecInvalid, compile_spec, extract_spec, scene_schema

        spec_mode = self.cfg.answer == "spec"
        images = [request.annotated_image] if (self.cfg.send_images and request.annotated_image is not None) else []
        if spec_mode:
            prompt = render_spec_prompt(request, with_image=bool(images))
        else:
            prompt = render_reward_prompt(request, self.cfg.patterns, with_image=bool(images))
        messages = [Message("user", prompt, images)]
        schema = ("reward_spec", scene_schema(request)) if spec_mode else None
        failures: list[tuple[str, str]] = []
        first_hash = ""
        for attempt in range(1, self.cfg.max_repairs + 1):
            kind = "reward" if attempt == 1 else "repair"
            try:
                reply, exchange = self._ask(kind, messages, request, schema)
            except VLMCannotAnswer as e:
                raise RewardGenerationFailed(request.instruction, failures, str(e)) from e
            except VLMRequestError as e:
                raise RewardGenerationFailed(request.instruction, failures, f"model unreachable: {e}") from e
            first_hash = first_hash or exchange.request_hash
            line = col = detail = None
            try:
                if spec_mode:
                    source = compile_spec(extract_spec(reply), request)  # trusted compiler
                else:
                    source = extract_code(reply)
                exchange.program = source
                program = compile_program(source, num_keypoints=request.num_keypoints,
                                          horizon=request.horizon, pool=self.pool)
            except NoCodeFound as e:
                reason, message = "format", str(e)
            except SpecInvalid as e:
                reason, message = "spec", str(e)
            except ProgramRejected as e:
                reason, message = e.reason, _rejection_message(e)
                line, col = getattr(e, "line", None), getattr(e, "col", None)
                detail = getattr(e, "detail", None)
            else:
                exchange.verdict = "accepted"
                self._record(exchange)
                stages = parse_stage_descriptions(source, program.num_stages)
                logger.info("reward program accepted after %d answer(s): %d stage(s): %s",
                            attempt, program.num_stages, "; ".join(stages))
                return RewardResponse(source=source, stages=stages, raw=reply, program=program,
                                      attempts=attempt, request_hash=first_hash)
            exchange.verdict = f"rejected ({reason}): {message}"
            self._record(exchange)
            failures.append((reason, message))
            tries_left = self.cfg.max_repairs - attempt
            logger.warning("reward program rejected (%s): %s; %d tr%s left", reason, message,
                           tries_left, "y" if tries_left == 1 else "ies")
            if tries_left:
                follow = (render_spec_repair(reason, message, tries_left - 1) if spec_mode else
                          render_repair(reason, message, line, col, tries_left - 1, detail))
                messages = messages + [Message("assistant", reply), Message("user", follow)]
        raise RewardGenerationFailed(request.instruction, failures,
                                     f"{self.cfg.max_repairs} answer(s) rejected by the sandbox")

    # ---- stage switching -----------------------------------------------------------------
    def stage_query(self, request: StageRequest) -> StageDecision:
        """Ask which stage the next chunk works on and whether to steer it.

        Unreadable replies are re-asked with the format reminder, at most ``cfg.max_repairs``
        answers; then ``StageQueryFailed`` (keep the current stage). Unreachable models raise
        ``StageQueryFailed`` too.
        """
        images = []
        if self.cfg.send_images:
            images = [im for im in (request.initial_image, request.current_image) if im is not None]
        messages = [Message("user", render_stage_prompt(request, with_images=bool(images)), images)]
        stage_schema = ("stage_decision", STAGE_DECISION_SCHEMA) if self.cfg.answer == "spec" else None
        problems: list[str] = []
        for attempt in range(1, self.cfg.max_repairs + 1):
            kind = "stage" if attempt == 1 else "stage_repair"
            try:
                reply, exchange = self._ask(kind, messages, request, stage_schema)
            except VLMRequestError as e:
                raise StageQueryFailed(f"stage query: model unreachable: {e}") from e
            try:
                decision = parse_stage_decision(reply, request.current_stage, request.num_stages,
                                                request.trigger)
            except StageReplyUnreadable as e:
                exchange.verdict = f"unreadable: {e}"
                self._record(exchange)
                problems.append(str(e))
                messages = messages + [Message("assistant", reply),
                                       Message("user", render_stage_repair(str(e), request.num_stages))]
                continue
            exchange.verdict = (f"{decision.action} stage {decision.stage} guidance "
                                f"{'on' if decision.guidance_on else 'off'}" + (" done" if decision.done else ""))
            self._record(exchange)
            logger.info("stage query (%s, stage %d): %s", request.trigger, request.current_stage,
                        exchange.verdict)
            return decision
        raise StageQueryFailed(f"no readable stage decision in {self.cfg.max_repairs} answer(s): "
                               + "; ".join(problems))


# A stage decision as JSON (spec mode asks servers for it); parse_stage_decision reads both forms.
STAGE_DECISION_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": ["stage", "guidance", "decision", "evidence"],
    "properties": {
        "stage": {"type": "integer", "minimum": 0, "maximum": 8},
        "guidance": {"enum": ["yes", "no"]},
        "decision": {"enum": ["advance", "maintain", "reinforce"]},
        "evidence": {"type": "string", "maxLength": 200},
    },
}


def _rejection_message(exc: Exception) -> str:
    message = getattr(exc, "message", None)
    return str(message) if message else str(exc)

"""``openai``: any OpenAI-compatible chat-completions server, through the ``openai`` client.

Works with Ollama (``http://127.0.0.1:11434/v1``, the default), vLLM, llama.cpp's server,
LM Studio or a hosted API. Images go as base64 PNG data URLs in a multimodal user message
(a text part, then one ``image_url`` part per image). The API key is read from the environment
variable ``cfg.api_key_env`` (local servers need none; a placeholder is sent).

In spec mode (``vlm.answer=spec``) the answer is constrained where the server supports it
(``vlm.response_format``): ``json_schema`` sends OpenAI's structured-output format (OpenAI,
vLLM, recent llama.cpp), ``json_object`` sends ``{"type": "json_object", "schema": ...}``
(llama-cpp-python's server turns the schema into a grammar; Ollama), ``none`` relies on the
prompt. The schema is sent with its ``$ref``s inlined (some grammar converters lack them).

Timeouts, connection errors, 429 and 5xx answers are retried ``cfg.max_retries`` times with
exponential backoff from ``cfg.backoff_s``; then ``VLMRequestError``. Authentication, unknown
model and other 4xx answers raise ``VLMConfigError`` at once: they need a config change.
"""

from __future__ import annotations

import base64
import logging
import os
import time
from typing import Any

import numpy as np

from rewards.vlm.client import Query, VLMClient
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import VLMConfigError, VLMRequestError
from rewards.vlm.registry import register_backend
from rewards.vlm.schema import Message

logger = logging.getLogger(__name__)

PLACEHOLDER_KEY = "not-needed"


def png_data_url(image: np.ndarray) -> str:
    """(H, W, 3) uint8 RGB -> ``data:image/png;base64,...``."""
    import cv2  # opencv-python-headless is a core dependency

    ok, buf = cv2.imencode(".png", cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError(f"could not PNG-encode an image of shape {image.shape}")
    return "data:image/png;base64," + base64.b64encode(buf.tobytes()).decode("ascii")


def to_openai_messages(messages: list[Message]) -> list[dict[str, Any]]:
    """Chat messages in the OpenAI format; user messages with images become content parts."""
    out = []
    for m in messages:
        if m.images:
            parts: list[dict[str, Any]] = [{"type": "text", "text": m.text}]
            parts += [{"type": "image_url", "image_url": {"url": png_data_url(im)}} for im in m.images]
            out.append({"role": m.role, "content": parts})
        else:
            out.append({"role": m.role, "content": m.text})
    return out


def _require_openai() -> Any:
    try:
        import openai
    except ImportError as e:
        raise VLMConfigError(
            "the openai VLM backend needs the `openai` package: pip install 'openai>=1.30' "
            "(or pip install -e '.[openai]'), or use --vlm mock"
        ) from e
    return openai


@register_backend("openai")
class OpenAIVLM(VLMClient):
    """Chat completions against ``cfg.base_url`` with model ``cfg.model``."""

    name = "openai"

    def __init__(self, cfg: VLMConfig) -> None:
        super().__init__(cfg)
        if not cfg.model:
            raise VLMConfigError("the openai VLM backend needs vlm.model, the name the server "
                                 "serves (e.g. --set vlm.model=qwen2.5vl:7b for Ollama)")
        openai = _require_openai()
        key = PLACEHOLDER_KEY
        if cfg.api_key_env:
            key = os.environ.get(cfg.api_key_env, "")
            if not key:
                raise VLMConfigError(f"vlm.api_key_env={cfg.api_key_env!r} but that environment "
                                     "variable is empty; export it or unset vlm.api_key_env")
        self._openai = openai
        # Retries are ours (logged, configurable backoff); the library's own are turned off.
        self._client = openai.OpenAI(base_url=cfg.base_url, api_key=key, timeout=cfg.timeout_s,
                                     max_retries=0)

    def _complete(self, query: Query) -> str:
        openai = self._openai
        retryable = (openai.APITimeoutError, openai.APIConnectionError, openai.RateLimitError,
                     openai.InternalServerError)
        payload = to_openai_messages(query.messages)
        extra: dict[str, Any] = {}
        if query.response_schema is not None and self.cfg.response_format != "none":
            extra["response_format"] = response_format(self.cfg.response_format, *query.response_schema)
        if query.timeout_s is not None:
            extra["timeout"] = query.timeout_s
        attempts = self.cfg.max_retries + 1
        last: Exception | None = None
        for attempt in range(1, attempts + 1):
            try:
                resp = self._client.chat.completions.create(
                    model=self.model, messages=payload, temperature=self.cfg.temperature,
                    max_tokens=self.cfg.max_tokens, **extra,
                )
            except retryable as e:
                last = e
                if attempt < attempts:
                    wait = self.cfg.backoff_s * 2 ** (attempt - 1)
                    logger.warning("VLM request %d/%d to %s failed (%s); retrying in %.1f s", attempt,
                                   attempts, self.cfg.base_url, _describe(e), wait)
                    time.sleep(wait)
                continue
            except (openai.APIResponseValidationError, ValueError) as e:  # ValueError: bad JSON
                raise VLMConfigError(
                    f"VLM server {self.cfg.base_url} did not answer in the OpenAI chat-completions "
                    f"format ({type(e).__name__}: {str(e)[:120]}); vlm.base_url must be the "
                    "server's OpenAI-compatible root, usually ending in /v1"
                ) from e
            except openai.APIStatusError as e:
                raise VLMConfigError(
                    f"VLM server {self.cfg.base_url} refused model {self.model!r}: HTTP "
                    f"{e.status_code}: {_describe(e)}; check vlm.model, vlm.base_url and the API key"
                ) from e
            return _reply_text(resp)
        raise VLMRequestError(
            f"VLM server {self.cfg.base_url} (model {self.model!r}) failed {attempts} time(s); "
            f"last error: {_describe(last)}. Is the server running (e.g. `ollama serve`) and "
            "vlm.base_url right? Raise vlm.timeout_s for slow models."
        ) from last


def inline_refs(schema: dict[str, Any]) -> dict[str, Any]:
    """``schema`` with every local ``{"$ref": "#/$defs/x"}`` replaced by its definition, and
    without ``$defs``, ``$schema`` and ``$id`` (no recursion in the project's schemas)."""
    defs = schema.get("$defs", {})

    def walk(node: Any) -> Any:
        if isinstance(node, dict):
            ref = node.get("$ref")
            if isinstance(ref, str) and ref.startswith("#/$defs/"):
                return walk(defs[ref.split("/")[-1]])
            return {k: walk(v) for k, v in node.items() if k not in ("$defs", "$schema", "$id")}
        if isinstance(node, list):
            return [walk(v) for v in node]
        return node

    return walk(schema)


def response_format(kind: str, name: str, schema: dict[str, Any]) -> dict[str, Any]:
    """The ``response_format`` request field for ``vlm.response_format`` ``kind``."""
    flat = inline_refs(schema)
    if kind == "json_object":
        return {"type": "json_object", "schema": flat}
    return {"type": "json_schema", "json_schema": {"name": name, "schema": flat, "strict": False}}


def _reply_text(resp: Any) -> str:
    """Text of the first choice; an empty or malformed answer is an empty string (the repair
    loop then asks again)."""
    try:
        content = resp.choices[0].message.content
    except (AttributeError, IndexError, TypeError):
        logger.warning("VLM answer without choices/message: %r", resp)
        return ""
    if getattr(resp.choices[0], "finish_reason", None) == "length":
        logger.warning("the VLM reply was cut at vlm.max_tokens; raise it if programs arrive truncated")
    if isinstance(content, list):  # some servers return content parts
        content = "".join(p.get("text", "") if isinstance(p, dict) else str(p) for p in content)
    return content or ""


def _describe(e: Exception | None) -> str:
    if e is None:
        return "unknown error"
    status = getattr(e, "status_code", None)
    text = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    return f"{type(e).__name__}{f' {status}' if status else ''}: {text[:200]}"

"""``VLMConfig``: which vision-language model writes the reward programs, and how to talk to it."""

from __future__ import annotations

from dataclasses import dataclass, field

ANSWERS = ("code", "spec")
RESPONSE_FORMATS = ("json_schema", "json_object", "none")


@dataclass
class VLMConfig:
    """Options of the VLM layer (``--set vlm.<name>=value``).

    backend: registry name, ``mock`` (deterministic, offline), ``openai`` (any
        OpenAI-compatible server: Ollama, vLLM, llama.cpp, LM Studio) or ``replay`` (answers from
        a recorded transcript).
    model: model name sent to the server (``openai``; e.g. ``qwen2.5vl:7b`` on Ollama). The
        mock and replay backends ignore it except in cache keys.
    base_url: the server's OpenAI-compatible root, ending in ``/v1``. Default: Ollama's.
    api_key_env: name of the environment variable holding the API key; ``None`` sends a
        placeholder key, which local servers accept.
    timeout_s: per-request timeout, seconds.
    max_retries: extra HTTP attempts after a timeout, connection error, 429 or 5xx.
    backoff_s: wait before the first retry, doubled after each further one.
    max_repairs: most answers asked of the model per reward program (the first answer counts);
        after each rejected one the rejection is sent back. Also bounds stage-query re-asks.
    temperature, max_tokens: sampling options sent with every request.
    send_images: attach the annotated / current images (turn off for text-only models).
    cache_dir: folder for the on-disk reply cache keyed by (request hash, backend, model);
        ``None`` disables the cache.
    replay_from: transcript file (``.json`` or ``.jsonl``) the ``replay`` backend answers from.
    record_to: ``.jsonl`` file every exchange is appended to as it happens (any backend).
    patterns: task-pattern snippets added to the reward prompt
        (``prompts/task_patterns_<name>.txt``).
    answer: what the model is asked to write: ``code`` (a program, the paper's format) or
        ``spec`` (a typed reward spec, JSON following ``rewards/vlm/reward_spec.schema.json``,
        compiled by trusted code into a program; both go through the same sandbox).
    response_format: how a spec (and, in spec mode, a stage decision) is constrained on the
        server (``openai``): ``json_schema`` (OpenAI structured outputs, vLLM, recent
        llama.cpp), ``json_object`` (a JSON object with the schema attached: llama-cpp-python's
        server, Ollama) or ``none`` (prompt only).
    time_budget_s: most seconds one episode may wait for the VLM, all its requests together
        (reward generation with repairs, stage queries); when spent, the next request fails at
        once (reward generation: the episode runs unsteered; a stage query: the stage is kept).
        ``None``: no budget.
    wait_notice_s: while a request runs longer than this, a "waiting for the VLM (N s)..."
        line is logged every ``wait_notice_s`` seconds.
    """

    backend: str = "mock"
    model: str = ""
    base_url: str = "http://127.0.0.1:11434/v1"
    api_key_env: str | None = None
    timeout_s: float = 120.0
    max_retries: int = 2
    backoff_s: float = 1.0
    max_repairs: int = 3
    temperature: float = 0.0
    max_tokens: int = 2048
    send_images: bool = True
    cache_dir: str | None = None
    replay_from: str | None = None
    record_to: str | None = None
    patterns: list[str] = field(default_factory=lambda: ["tabletop"])
    answer: str = "code"
    response_format: str = "json_schema"
    time_budget_s: float | None = 600.0
    wait_notice_s: float = 30.0

    def __post_init__(self) -> None:
        if not isinstance(self.backend, str) or not self.backend:
            raise ValueError("vlm.backend must be a backend name such as 'mock', 'openai' or 'replay'")
        if self.timeout_s <= 0:
            raise ValueError(f"vlm.timeout_s must be > 0 seconds, got {self.timeout_s}")
        if self.max_retries < 0:
            raise ValueError(f"vlm.max_retries must be >= 0, got {self.max_retries}")
        if self.backoff_s < 0:
            raise ValueError(f"vlm.backoff_s must be >= 0 seconds, got {self.backoff_s}")
        if self.max_repairs < 1:
            raise ValueError(f"vlm.max_repairs must be >= 1 (tries per program), got {self.max_repairs}")
        if not 0.0 <= self.temperature <= 2.0:
            raise ValueError(f"vlm.temperature must lie in [0, 2], got {self.temperature}")
        if self.max_tokens < 64:
            raise ValueError(f"vlm.max_tokens must be >= 64 (a reward program needs room), got {self.max_tokens}")
        if self.record_to is not None and not str(self.record_to).endswith(".jsonl"):
            raise ValueError(f"vlm.record_to must name a .jsonl file, got {self.record_to!r}")
        if self.answer not in ANSWERS:
            raise ValueError(f"vlm.answer must be one of {list(ANSWERS)}, got {self.answer!r}")
        if self.response_format not in RESPONSE_FORMATS:
            raise ValueError(f"vlm.response_format must be one of {list(RESPONSE_FORMATS)}, "
                             f"got {self.response_format!r}")
        if self.time_budget_s is not None and not self.time_budget_s > 0:
            raise ValueError(f"vlm.time_budget_s must be > 0 seconds or null, got {self.time_budget_s}")
        if not self.wait_notice_s > 0:
            raise ValueError(f"vlm.wait_notice_s must be > 0 seconds, got {self.wait_notice_s}")
        for name in self.patterns:
            if not name or not all(c.isalnum() or c == "_" for c in name):
                raise ValueError(f"vlm.patterns entries are snippet names like 'tabletop', got {name!r}")

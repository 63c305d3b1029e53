"""Transcripts: every exchange with a VLM, in order, as plain JSON.

An exchange is ``{kind, request_hash, prompt, image_sha, reply, program, verdict, backend,
model, cached}``:

kind: "reward" (first reward-program request), "repair" (follow-up after a rejection) or
    "stage" / "stage_repair" (stage-switch queries).
request_hash: ``hashing.request_hash`` of the whole conversation sent (model-independent).
prompt: the text of the last user message (the full prompt, or the repair note).
image_sha: sha256 of each image sent with that conversation, in order.
reply: the model's text answer.
program: the program source extracted from the reply (reward kinds), else None.
verdict: "accepted", "rejected (<reason>): <message>", or the parsed stage decision.

The episode recorder stores ``Transcript.to_dicts()`` and rebuilds it with
``Transcript.from_dicts``; ``save``/``load`` write a ``.json`` document or ``.jsonl`` lines.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

FORMAT = "vls-vlm-transcript"
KINDS = ("reward", "repair", "stage", "stage_repair")


@dataclass
class Exchange:
    """One request/reply pair (see the module docstring for the fields)."""

    kind: str
    request_hash: str
    prompt: str
    reply: str
    image_sha: list[str] = field(default_factory=list)
    program: str | None = None
    verdict: str | None = None
    backend: str = ""
    model: str = ""
    cached: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"exchange kind {self.kind!r} is not one of {KINDS}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Exchange:
        required = {"kind", "request_hash", "prompt", "reply"}
        missing = required - set(data)
        if missing:
            raise ValueError(f"transcript exchange lacks field(s) {sorted(missing)}: {sorted(data)}")
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in data.items() if k in known})


class Transcript:
    """An ordered list of ``Exchange`` with lookup by request hash."""

    def __init__(self, exchanges: list[Exchange] | None = None, source: str = "<memory>") -> None:
        self.exchanges: list[Exchange] = list(exchanges or [])
        self.source = source

    def __len__(self) -> int:
        return len(self.exchanges)

    def __iter__(self) -> Iterator[Exchange]:
        return iter(self.exchanges)

    def add(self, exchange: Exchange) -> None:
        self.exchanges.append(exchange)

    def find_all(self, req_hash: str) -> list[Exchange]:
        """Every exchange recorded for this request hash, in recording order."""
        return [e for e in self.exchanges if e.request_hash == req_hash]

    def to_dicts(self) -> list[dict[str, Any]]:
        return [e.to_dict() for e in self.exchanges]

    @classmethod
    def from_dicts(cls, rows: list[dict[str, Any]], source: str = "<memory>") -> Transcript:
        if not isinstance(rows, list):
            raise ValueError(f"{source}: a transcript is a list of exchanges, got {type(rows).__name__}")
        return cls([Exchange.from_dict(r) for r in rows], source=source)

    def save(self, path: str | Path) -> Path:
        """Write as ``.jsonl`` (one exchange per line) or ``.json`` (one document), atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".jsonl":
            text = "".join(json.dumps(row, sort_keys=True) + "\n" for row in self.to_dicts())
        elif path.suffix == ".json":
            text = json.dumps({"format": FORMAT, "exchanges": self.to_dicts()}, indent=1, sort_keys=True)
        else:
            raise ValueError(f"transcript file {path} must end in .json or .jsonl")
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
        tmp.write_text(text)
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> Transcript:
        """Read a ``.jsonl`` or ``.json`` transcript (a document with ``exchanges`` or a list)."""
        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"transcript {path} does not exist; record one with "
                                    "vlm.record_to=FILE.jsonl or from an episode recording")
        text = path.read_text()
        try:
            if path.suffix == ".jsonl":
                rows = [json.loads(line) for line in text.splitlines() if line.strip()]
            else:
                doc = json.loads(text)
                rows = doc.get("exchanges") if isinstance(doc, dict) else doc
        except json.JSONDecodeError as e:
            raise ValueError(f"transcript {path} is not valid JSON: {e}") from e
        return cls.from_dicts(rows, source=str(path))

    @staticmethod
    def append_line(path: str | Path, exchange: Exchange) -> None:
        """Append one exchange to a ``.jsonl`` file (used by ``VLMConfig.record_to``)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("a") as f:
            f.write(json.dumps(exchange.to_dict(), sort_keys=True) + "\n")

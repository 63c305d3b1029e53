"""On-disk reply cache: one small JSON file per (request hash, backend, model, options) key.

Writes go to a temporary file that is renamed, so concurrent episodes never read half a file.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

logger = logging.getLogger(__name__)


class ReplyCache:
    """``get(key) -> reply | None`` and ``put(key, reply, **meta)`` under ``root/<k[:2]>/<k>.json``."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.hits = 0
        self.misses = 0

    def _path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.json"

    def get(self, key: str) -> str | None:
        path = self._path(key)
        try:
            doc = json.loads(path.read_text())
            reply = doc["reply"]
        except FileNotFoundError:
            self.misses += 1
            return None
        except (OSError, ValueError, KeyError, TypeError) as e:
            logger.warning("ignoring unreadable VLM cache entry %s: %s", path, e)
            self.misses += 1
            return None
        if not isinstance(reply, str):
            self.misses += 1
            return None
        self.hits += 1
        return reply

    def put(self, key: str, reply: str, **meta: object) -> None:
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
        tmp.write_text(json.dumps({"key": key, "reply": reply, **meta}, sort_keys=True))
        os.replace(tmp, path)

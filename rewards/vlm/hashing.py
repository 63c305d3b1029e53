"""Content hashes of VLM requests: the same prompt text and image bytes give the same hash on
every machine, so a recorded transcript can be replayed and a reply cache shared."""

from __future__ import annotations

import hashlib
import json

import numpy as np

from rewards.vlm.schema import Message


def image_sha(image: np.ndarray) -> str:
    """sha256 of an (H, W, 3) uint8 image's shape and raw bytes (not of an encoding)."""
    arr = np.ascontiguousarray(image)
    h = hashlib.sha256(f"{arr.shape}|{arr.dtype.str}|".encode())
    h.update(arr.tobytes())
    return h.hexdigest()


def request_hash(kind: str, messages: list[Message]) -> str:
    """Hash of a conversation: kind, and every message's role, text and image hashes.

    Model-independent, so a transcript recorded with one model replays under any config.
    """
    doc = {
        "kind": kind,
        "messages": [
            {"role": m.role, "text": m.text, "images": [image_sha(im) for im in m.images]}
            for m in messages
        ],
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:32]


def cache_key(req_hash: str, backend: str, model: str, options: dict) -> str:
    """Key of one reply in the cache: the request plus who answered it and with which options."""
    doc = {"request": req_hash, "backend": backend, "model": model, "options": options}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:32]

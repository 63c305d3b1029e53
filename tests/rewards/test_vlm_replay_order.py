"""The replay backend answers a request whose hash was never recorded (prompts changed since the
recording) with the next untaken recorded reply of its kind, and refuses once none is left."""

import pytest

from rewards.vlm.client import Query
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import ReplayMiss
from rewards.vlm.replay import ReplayVLM
from rewards.vlm.transcript import Transcript


def _transcript():
    rows = [{"kind": "reward", "request_hash": "a" * 32, "prompt": "p", "reply": "first"},
            {"kind": "stage", "request_hash": "b" * 32, "prompt": "q", "reply": "stage one"},
            {"kind": "reward", "request_hash": "c" * 32, "prompt": "p2", "reply": "second"}]
    return Transcript.from_dicts(rows, source="rec.h5")


def _query(kind, req_hash):
    return Query(kind, [], None, req_hash)


def test_recorded_hashes_answer_exactly_and_new_ones_take_the_next_of_their_kind(caplog):
    vlm = ReplayVLM(VLMConfig(backend="replay"), transcript=_transcript())
    assert vlm._complete(_query("reward", "c" * 32)) == "second"
    assert vlm._complete(_query("reward", "f" * 32)) == "first"  # unrecorded: the next untaken reward
    assert "differs from every recorded one" in caplog.text
    assert vlm._complete(_query("stage", "e" * 32)) == "stage one"
    with pytest.raises(ReplayMiss):
        vlm._complete(_query("reward", "d" * 32))  # no reward reply left

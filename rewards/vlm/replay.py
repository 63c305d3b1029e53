"""``replay``: answers every request with the reply recorded for the same request hash.

The transcript comes from ``VLMConfig.replay_from`` (``.json``/``.jsonl``) or is passed in
(``make_vlm(cfg, transcript=Transcript.from_dicts(recording["vlm"]))``). When the same request
was recorded several times, the n-th identical request gets the n-th recorded reply (the last
one once they run out), so replays of sampled models stay faithful.

A request whose hash was never recorded (the prompt templates changed since the recording was
made) gets the next recorded reply of the same kind that no request has taken yet, in recorded
order, with a warning: the recorded episode's answers are what its decisions depended on. A
request with nothing of its kind left raises ``ReplayMiss`` naming its hash.
"""

from __future__ import annotations

import logging
from collections import defaultdict

from rewards.vlm.client import Query, VLMClient
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import ReplayMiss, VLMConfigError
from rewards.vlm.registry import register_backend
from rewards.vlm.transcript import Transcript

logger = logging.getLogger(__name__)


@register_backend("replay")
class ReplayVLM(VLMClient):
    name = "replay"
    default_model = "replay"
    cacheable = False  # the transcript is the cache

    def __init__(self, cfg: VLMConfig, transcript: Transcript | None = None) -> None:
        super().__init__(cfg)
        if transcript is None:
            if not cfg.replay_from:
                raise VLMConfigError("the replay backend needs a transcript: set "
                                     "vlm.replay_from=PATH (.json or .jsonl) or pass transcript=")
            transcript = Transcript.load(cfg.replay_from)
        self.recorded = transcript
        self._served: dict[str, int] = defaultdict(int)
        self._taken: set[int] = set()  # indices of recorded exchanges already answered

    def _complete(self, query: Query) -> str:
        hits = [i for i, e in enumerate(self.recorded) if e.request_hash == query.request_hash]
        if hits:
            n = self._served[query.request_hash]
            self._served[query.request_hash] = n + 1
            index = hits[min(n, len(hits) - 1)]
        else:
            left = [i for i, e in enumerate(self.recorded) if e.kind == query.kind and i not in self._taken]
            if not left:
                raise ReplayMiss(query.request_hash, query.kind, self.recorded.source, len(self.recorded))
            index = left[0]
            logger.warning("replay: request %s (%s) differs from every recorded one (the prompt changed "
                           "since %s was recorded); answering with recorded exchange %d of that kind",
                           query.request_hash[:8], query.kind, self.recorded.source, index)
        self._taken.add(index)
        return self.recorded.exchanges[index].reply

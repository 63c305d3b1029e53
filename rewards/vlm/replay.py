"""``replay``: answers every request with the reply recorded for the same request hash.

The transcript comes from ``VLMConfig.replay_from`` (``.json``/``.jsonl``) or is passed in
(``make_vlm(cfg, transcript=Transcript.from_dicts(recording["vlm"]))``). When the same request
was recorded several times, the n-th identical request gets the n-th recorded reply (the last
one once they run out), so replays of sampled models stay faithful. A request that was never
recorded raises ``ReplayMiss`` naming its hash.
"""

from __future__ import annotations

from collections import defaultdict

from rewards.vlm.client import Query, VLMClient
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import ReplayMiss, VLMConfigError
from rewards.vlm.registry import register_backend
from rewards.vlm.transcript import Transcript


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

    def _complete(self, query: Query) -> str:
        hits = self.recorded.find_all(query.request_hash)
        if not hits:
            raise ReplayMiss(query.request_hash, query.kind, self.recorded.source, len(self.recorded))
        n = self._served[query.request_hash]
        self._served[query.request_hash] = n + 1
        return hits[min(n, len(hits) - 1)].reply

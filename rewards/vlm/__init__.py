"""VLM backends that write reward programs and answer stage-switch queries.

```python
from rewards.vlm import VLMConfig, RewardRequest, StageRequest, make_vlm
vlm = make_vlm(VLMConfig(backend="mock"))          # or "openai", "replay"
resp = vlm.generate_rewards(RewardRequest(instruction, keypoints, labels, annotated, horizon=16))
resp.program.reward(1, keypoints, traj)            # the sandbox's RewardProgram
decision = vlm.stage_query(StageRequest(instruction, resp.stages, 1, "reward_high", 0.85))
```

``generate_rewards`` raises ``RewardGenerationFailed`` when no program passes the sandbox after
the repair loop: the runner catches it and runs the episode unsteered.
"""

from rewards.vlm import mock, openai_backend, replay  # noqa: F401  (register the backends)
from rewards.vlm.client import Query, VLMClient
from rewards.vlm.config import VLMConfig
from rewards.vlm.errors import (
    NoCodeFound,
    ReplayMiss,
    RewardGenerationFailed,
    StageQueryFailed,
    StageReplyUnreadable,
    VLMCannotAnswer,
    VLMConfigError,
    VLMError,
    VLMRequestError,
)
from rewards.vlm.parsing import extract_code, parse_stage_decision, parse_stage_descriptions
from rewards.vlm.prompting import render_reward_prompt, render_stage_prompt
from rewards.vlm.registry import VLM_BACKENDS, make_vlm, register_backend
from rewards.vlm.schema import (
    Message,
    RewardRequest,
    RewardResponse,
    StageDecision,
    StageRequest,
)
from rewards.vlm.transcript import Exchange, Transcript

__all__ = [
    "VLM_BACKENDS", "Exchange", "Message", "NoCodeFound", "Query", "ReplayMiss", "RewardGenerationFailed",
    "RewardRequest", "RewardResponse", "StageDecision", "StageQueryFailed", "StageReplyUnreadable",
    "StageRequest", "Transcript", "VLMCannotAnswer", "VLMClient", "VLMConfig", "VLMConfigError",
    "VLMError", "VLMRequestError", "extract_code", "make_vlm", "parse_stage_decision",
    "parse_stage_descriptions", "register_backend", "render_reward_prompt", "render_stage_prompt",
]

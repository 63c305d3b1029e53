"""The backend-independent client: repair loop, cache, transcript, replay, config, registry."""

import json

import numpy as np
import pytest

from rewards.vlm import (
    VLM_BACKENDS,
    ReplayMiss,
    RewardGenerationFailed,
    RewardRequest,
    StageQueryFailed,
    StageRequest,
    Transcript,
    VLMClient,
    VLMConfig,
    make_vlm,
)
from vls.config import build_config, from_dict, to_dict

GOOD = """```python
# Task breakdown:
# Stage 1: Move the gripper to the red cube
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = torch.tensor([0, 1], dtype=torch.long, device=keypoints.device)
    target = keypoints[idx].mean(dim=0)
    dist = torch.norm(action_sequence - target, dim=-1)
    reward = -(dist ** 2).mean(dim=1)
    return reward.mean()
```"""

FORBIDDEN = """Here it is:
```python
# Stage 1: Move the gripper to the red cube
num_stages = 1
import os

def stage1_guidance(keypoints, action_sequence):
    os.system("touch /tmp/pwned")
    return -(action_sequence - keypoints[0]).norm(dim=-1).mean()
```"""

LABELS = ["red cube", "red cube", "green plate"]
KEYPOINTS = [[0.5, -0.1, 0.04], [0.52, -0.1, 0.03], [0.3, 0.2, 0.008]]
IMAGE = np.arange(12 * 16 * 3, dtype=np.uint8).reshape(12, 16, 3)


class Scripted(VLMClient):
    """Answers with the given replies in order and keeps every query it was asked."""

    name = "scripted"
    default_model = "scripted-v0"

    def __init__(self, cfg, replies):
        super().__init__(cfg)
        self.replies = list(replies)
        self.queries = []

    def _complete(self, query):
        self.queries.append(query)
        return self.replies.pop(0)


def req(image=IMAGE, instruction="touch the red cube"):
    return RewardRequest(instruction, KEYPOINTS, LABELS, image, horizon=8)


def test_repair_loop_sends_the_rejection_back_and_accepts_the_fix():
    vlm = Scripted(VLMConfig(), [FORBIDDEN, GOOD])
    resp = vlm.generate_rewards(req())
    assert resp.attempts == 2 and resp.num_stages == 1
    assert resp.stages == ["Move the gripper to the red cube"]
    first, second = vlm.queries
    assert first.kind == "reward" and len(first.messages) == 1
    assert len(first.messages[0].images) == 1  # the annotated image travels with the prompt
    assert second.kind == "repair"
    roles = [m.role for m in second.messages]
    assert roles == ["user", "assistant", "user"] and second.messages[1].text == FORBIDDEN
    note = second.messages[2].text
    assert "(forbidden)" in note and "line 3" in note and "Tries left after this one: 1" in note
    verdicts = [e.verdict for e in vlm.transcript]
    assert verdicts[0].startswith("rejected (forbidden)") and verdicts[1] == "accepted"
    assert [e.kind for e in vlm.transcript] == ["reward", "repair"]
    assert resp.request_hash == vlm.transcript.exchanges[0].request_hash


def test_repair_loop_gives_up_after_max_repairs_with_every_reason():
    vlm = Scripted(VLMConfig(max_repairs=3), [FORBIDDEN, "I am not sure.", FORBIDDEN, GOOD])
    with pytest.raises(RewardGenerationFailed) as info:
        vlm.generate_rewards(req())
    err = info.value
    assert [r for r, _ in err.attempts] == ["forbidden", "format", "forbidden"]
    assert "3 answer(s) rejected" in str(err) and "touch the red cube" in str(err)
    assert len(vlm.queries) == 3 and vlm.replies == [GOOD]  # no fourth try


def test_send_images_off_sends_text_only():
    vlm = Scripted(VLMConfig(send_images=False), [GOOD])
    vlm.generate_rewards(req())
    msg = vlm.queries[0].messages[0]
    assert msg.images == [] and "No image is attached" in msg.text


def test_cache_hit_skips_the_backend(tmp_path):
    cfg = VLMConfig(cache_dir=str(tmp_path / "cache"))
    first = Scripted(cfg, [GOOD])
    a = first.generate_rewards(req())
    second = Scripted(cfg, [])  # would fail if asked
    b = second.generate_rewards(req())
    assert b.source == a.source and second.calls == 0 and second.cache.hits == 1
    assert second.transcript.exchanges[0].cached and not first.transcript.exchanges[0].cached
    # a different image or model is a different key
    third = Scripted(cfg, [GOOD])
    third.generate_rewards(req(image=IMAGE[::-1].copy()))
    fourth = Scripted(VLMConfig(cache_dir=cfg.cache_dir, model="other"), [GOOD])
    fourth.generate_rewards(req())
    assert third.calls == 1 and fourth.calls == 1


def test_transcript_round_trip_and_replay(tmp_path):
    vlm = Scripted(VLMConfig(record_to=str(tmp_path / "live.jsonl")), [FORBIDDEN, GOOD, "stage 1\nguidance: no"])
    seen = []
    vlm.add_listener(seen.append)
    resp = vlm.generate_rewards(req())
    vlm.stage_query(StageRequest("touch the red cube", resp.stages, 1, "reward_high", 0.9,
                                 initial_image=IMAGE, current_image=IMAGE))
    transcript = vlm.new_transcript()
    assert len(transcript) == 3 and len(vlm.transcript) == 0 and len(seen) == 3
    row = transcript.exchanges[0].to_dict()
    assert set(row) >= {"kind", "request_hash", "prompt", "image_sha", "reply", "program", "verdict"}
    assert row["program"] and "import os" in row["program"] and len(row["image_sha"]) == 1
    assert len(transcript.exchanges[2].image_sha) == 2
    live = Transcript.load(tmp_path / "live.jsonl")
    assert live.to_dicts() == transcript.to_dicts()
    for name in ("t.json", "t.jsonl"):
        transcript.save(tmp_path / name)
        assert Transcript.load(tmp_path / name).to_dicts() == transcript.to_dicts()
    json.loads((tmp_path / "t.json").read_text())  # a plain JSON document

    replay = make_vlm(VLMConfig(backend="replay", replay_from=str(tmp_path / "t.json")))
    again = replay.generate_rewards(req())
    assert again.source == resp.source and again.attempts == 2
    d = replay.stage_query(StageRequest("touch the red cube", resp.stages, 1, "reward_high", 0.9,
                                        initial_image=IMAGE, current_image=IMAGE))
    assert (d.stage, d.guidance_on) == (1, False)
    # the recorder's list of dicts works as well
    from_rows = make_vlm(VLMConfig(backend="replay"), transcript=Transcript.from_dicts(transcript.to_dicts()))
    assert from_rows.generate_rewards(req()).source == resp.source


def test_replay_miss_names_the_hash(tmp_path):
    Transcript().save(tmp_path / "empty.jsonl")
    replay = make_vlm(VLMConfig(backend="replay", replay_from=str(tmp_path / "empty.jsonl")))
    with pytest.raises(ReplayMiss, match=r"no recorded reward reply for request [0-9a-f]{32}") as info:
        replay.generate_rewards(req())
    assert info.value.request_hash in str(info.value)
    with pytest.raises(ValueError, match="replay_from"):
        make_vlm(VLMConfig(backend="replay"))


def test_replay_serves_repeated_requests_in_recorded_order(tmp_path):
    rec = Scripted(VLMConfig(), ["stage 1\nguidance: yes", "stage 2\nguidance: yes"])
    q = StageRequest("x", ["a", "b"], 1, "gripper", gripper_closed=True)
    assert [rec.stage_query(q).stage for _ in range(2)] == [1, 2]
    replay = make_vlm(VLMConfig(backend="replay"), transcript=rec.transcript)
    assert [replay.stage_query(q).stage for _ in range(3)] == [1, 2, 2]


def test_stage_query_re_asks_unreadable_replies_then_fails():
    vlm = Scripted(VLMConfig(max_repairs=2), ["I think we are fine", "stage 2\nguidance: yes"])
    d = vlm.stage_query(StageRequest("x", ["a", "b"], 1, "gripper", gripper_closed=True))
    assert (d.action, d.stage) == ("advance", 2)
    assert [e.kind for e in vlm.transcript] == ["stage", "stage_repair"]
    assert "exactly four lines" in vlm.queries[1].messages[-1].text
    bad = Scripted(VLMConfig(max_repairs=2), ["hm", "stage 7\nguidance: yes"])
    with pytest.raises(StageQueryFailed, match="stage 7 does not exist"):
        bad.stage_query(StageRequest("x", ["a", "b"], 1, "reward_low"))


def test_config_validation_and_round_trip():
    cfg = build_config(VLMConfig, overrides=["backend=openai", "model=qwen2.5vl:7b", "max_repairs=2"])
    assert from_dict(VLMConfig, to_dict(cfg)) == cfg
    for bad, match in [({"timeout_s": 0}, "timeout_s"), ({"max_repairs": 0}, "max_repairs"),
                       ({"record_to": "x.json"}, "jsonl"), ({"patterns": ["../x"]}, "patterns"),
                       ({"temperature": 3.0}, "temperature")]:
        with pytest.raises(ValueError, match=match):
            VLMConfig(**bad)
    with pytest.raises(ValueError, match=r"unknown VLM backend 'gpt'; choose from \['mock', 'openai', 'replay'"):
        make_vlm(VLMConfig(backend="gpt"))
    assert {"mock", "openai", "replay"} <= set(VLM_BACKENDS)


def test_request_validation():
    with pytest.raises(ValueError, match="one object name per keypoint"):
        RewardRequest("x", KEYPOINTS, LABELS[:2])
    with pytest.raises(ValueError, match=r"\(K, 3\)"):
        RewardRequest("x", [[0.0, 1.0]], ["a"])
    with pytest.raises(ValueError, match="uint8"):
        RewardRequest("x", KEYPOINTS, LABELS, np.zeros((4, 4, 3), np.float32))
    with pytest.raises(ValueError, match="centres names 'teapot', which labels no keypoint"):
        RewardRequest("x", KEYPOINTS, LABELS, centres={"teapot": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="3 finite numbers"):
        RewardRequest("x", KEYPOINTS, LABELS, centres={LABELS[0]: [0.0, float("nan"), 0.0]})
    with pytest.raises(ValueError, match="current_stage"):
        StageRequest("x", ["a"], 2, "reward_low")
    with pytest.raises(ValueError, match="trigger"):
        StageRequest("x", ["a"], 1, "timer")

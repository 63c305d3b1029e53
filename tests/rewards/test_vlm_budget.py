"""The VLM client's edges: the openai backend asks for specs with a response format, a non-JSON
answer is one line, the per-episode time budget and its "waiting" line, JSON stage decisions,
and the prompts load without importing vls."""

import json
import logging
import subprocess
import sys
import time

import pytest

pytest.importorskip("openai")

from test_vlm_openai import KEYPOINTS, LABELS, FakeServer  # noqa: E402

from rewards.vlm import (  # noqa: E402
    RewardGenerationFailed,
    RewardRequest,
    StageQueryFailed,
    StageRequest,
    VLMConfig,
    VLMError,
    make_vlm,
)
from rewards.vlm.client import STAGE_DECISION_SCHEMA, Query, VLMClient  # noqa: E402
from rewards.vlm.openai_backend import inline_refs  # noqa: E402
from rewards.vlm.parsing import parse_stage_decision  # noqa: E402
from rewards.vlm.spec import scene_schema  # noqa: E402

SPEC = json.dumps({"stages": [{"description": "Move the gripper to touch the red cube",
                               "terms": [{"type": "reach", "object": "red cube"}]}]})


@pytest.fixture
def server(monkeypatch):
    for var in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy"):
        monkeypatch.delenv(var, raising=False)
    s = FakeServer()
    yield s
    s.close()


def cfg(server, **kw):
    opts = dict(backend="openai", base_url=server.url, model="fake", timeout_s=5.0, max_retries=0,
                backoff_s=0.01, send_images=False)
    opts.update(kw)
    return VLMConfig(**opts)


def req():
    return RewardRequest("touch the red cube", KEYPOINTS, LABELS, None, horizon=8)


@pytest.mark.parametrize("fmt", ["json_schema", "json_object"])
def test_spec_mode_sends_the_schema_as_response_format(server, fmt):
    server.script = [("ok", SPEC)]
    resp = make_vlm(cfg(server, answer="spec", response_format=fmt)).generate_rewards(req())
    assert resp.num_stages == 1
    body = server.requests[0]["body"]
    rf = body["response_format"]
    assert rf["type"] == fmt
    schema = rf["json_schema"]["schema"] if fmt == "json_schema" else rf["schema"]
    assert "$ref" not in json.dumps(schema) and schema == inline_refs(scene_schema(req()))
    term = schema["properties"]["stages"]["items"]["properties"]["terms"]["items"]
    for variant in term["anyOf"]:
        assert variant["properties"]["object"]["enum"] == ["green plate", "red cube"]  # the scene's names only
    assert "reward SPEC" in body["messages"][0]["content"]


def test_code_mode_and_response_format_none_send_no_response_format(server):
    server.script = [("ok", SPEC)]
    make_vlm(cfg(server, answer="spec", response_format="none")).generate_rewards(req())
    assert "response_format" not in server.requests[0]["body"]


@pytest.mark.parametrize("body", [b"<html>not json</html>", b"{\"choices\": 3"])
def test_a_non_json_answer_is_a_one_line_error(server, body):
    server.script = [("raw", body)]
    with pytest.raises(VLMError) as info:
        make_vlm(cfg(server)).generate_rewards(req())
    assert "\n" not in str(info.value)


class Slow(VLMClient):
    name = "slow"

    def __init__(self, cfg, delay, reply):
        super().__init__(cfg)
        self.delay, self.reply = delay, reply

    def _complete(self, query: Query) -> str:
        time.sleep(self.delay)
        return self.reply


GOOD = "```python\nnum_stages = 1\n\ndef stage1_guidance(keypoints, action_sequence):\n    " \
       "return -((action_sequence - keypoints[0]) ** 2).sum(dim=-1).mean()\n```"


def test_the_episode_time_budget_stops_further_requests_and_resets_per_episode(caplog):
    vlm = Slow(VLMConfig(time_budget_s=0.3, wait_notice_s=0.1), 0.35, GOOD)
    caplog.set_level(logging.INFO, logger="rewards.vlm.client")
    vlm.new_transcript()
    vlm.generate_rewards(req())  # the first request may run past the budget ...
    assert any("waiting for the VLM (0 s)" in r.getMessage() or "waiting for the VLM" in r.getMessage()
               for r in caplog.records)
    stage = StageRequest("touch the red cube", ["touch it"], 1, "reward_high", 0.9)
    with pytest.raises(StageQueryFailed, match="time budget"):  # ... the next one is refused at once
        vlm.stage_query(stage)
    with pytest.raises(RewardGenerationFailed, match="time budget of this episode"):
        vlm.generate_rewards(req())
    vlm.new_transcript()  # a new episode
    assert vlm.generate_rewards(req()).num_stages == 1


def test_json_stage_decisions_parse_like_the_text_format():
    d = parse_stage_decision('{"stage": 2, "guidance": "yes", "decision": "advance", "evidence": "grasped"}', 1, 2,
                             "gripper")
    assert (d.action, d.stage, d.guidance_on, d.evidence) == ("advance", 2, True, "grasped")
    d = parse_stage_decision('```json\n{"stage": 0, "guidance": false}\n```', 2, 2, "reward_high")
    assert d.done and not d.guidance_on
    assert set(STAGE_DECISION_SCHEMA["required"]) == {"stage", "guidance", "decision", "evidence"}


def test_rewards_vlm_imports_no_vls_and_finds_its_prompts():
    code = ("import sys; from rewards.vlm.prompting import load_template; load_template('reward_spec.txt'); "
            "import rewards.vlm; assert not [m for m in sys.modules if m == 'vls' or m.startswith('vls.')], "
            "[m for m in sys.modules if m.startswith('vls')]")
    subprocess.run([sys.executable, "-c", code], check=True)

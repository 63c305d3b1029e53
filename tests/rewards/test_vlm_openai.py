"""The openai backend against a fake OpenAI-compatible server on 127.0.0.1, through the real
``openai`` client library: request shape, retries on 500, timeouts, garbage replies."""

import base64
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

pytest.importorskip("openai")

from rewards.vlm import (  # noqa: E402
    RewardGenerationFailed,
    RewardRequest,
    StageRequest,
    VLMConfig,
    VLMConfigError,
    make_vlm,
)

GOOD = """Here is the program.
```python
# Task breakdown:
# Stage 1: Move the gripper to the red cube
num_stages = 1

def stage1_guidance(keypoints, action_sequence):
    idx = torch.tensor([0, 1], dtype=torch.long, device=keypoints.device)
    target = keypoints[idx].mean(dim=0)
    reward = -(torch.norm(action_sequence - target, dim=-1) ** 2).mean(dim=1)
    return reward.mean()
```"""

LABELS = ["red cube", "red cube", "green plate"]
KEYPOINTS = [[0.5, -0.1, 0.04], [0.52, -0.1, 0.03], [0.3, 0.2, 0.008]]
IMAGE = np.zeros((12, 20, 3), np.uint8)
IMAGE[:, :10, 0] = 255  # left half red


class FakeServer:
    """A chat-completions endpoint answering from a script of actions:
    ("ok", text) | ("status", code) | ("sleep", seconds) | ("raw", body bytes)."""

    def __init__(self):
        self.script, self.requests = [], []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.requests.append({"path": self.path, "body": body, "headers": {k.lower(): v for k, v in self.headers.items()}})
                kind, arg = server.script.pop(0) if server.script else ("status", 599)
                if kind == "sleep":
                    time.sleep(arg)
                    kind, arg = "ok", GOOD
                if kind == "status":
                    self._send(arg, json.dumps({"error": {"message": f"scripted {arg}"}}).encode())
                elif kind == "raw":
                    self._send(200, arg)
                else:
                    reply = {"id": "c1", "object": "chat.completion", "created": 0, "model": body["model"],
                             "choices": [{"index": 0, "finish_reason": "stop",
                                          "message": {"role": "assistant", "content": arg}}],
                             "usage": {"prompt_tokens": 1, "completion_tokens": 1, "total_tokens": 2}}
                    self._send(200, json.dumps(reply).encode())

            def _send(self, code, data):
                try:
                    self.send_response(code)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):  # the client timed out
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.02},
                                       daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server(monkeypatch):
    for var in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy"):
        monkeypatch.delenv(var, raising=False)
    s = FakeServer()
    yield s
    s.close()


def client(server, **kw):
    opts = dict(backend="openai", base_url=server.url, model="fake-vl-7b", timeout_s=5.0,
                max_retries=2, backoff_s=0.01)
    opts.update(kw)
    return make_vlm(VLMConfig(**opts))


def req():
    return RewardRequest("touch the red cube", KEYPOINTS, LABELS, IMAGE, horizon=8)


def test_request_shape_text_and_png_image_part(server, monkeypatch):
    monkeypatch.setenv("FAKE_VLM_KEY", "sk-test-123")
    server.script = [("ok", GOOD)]
    resp = client(server, api_key_env="FAKE_VLM_KEY", temperature=0.2, max_tokens=512).generate_rewards(req())
    assert resp.num_stages == 1 and resp.stages == ["Move the gripper to the red cube"]
    (sent,) = server.requests
    assert sent["path"] == "/v1/chat/completions"
    assert sent["headers"]["authorization"] == "Bearer sk-test-123"
    body = sent["body"]
    assert body["model"] == "fake-vl-7b" and body["temperature"] == 0.2 and body["max_tokens"] == 512
    (msg,) = body["messages"]
    assert msg["role"] == "user"
    text, image = msg["content"]
    assert text["type"] == "text" and 'Instruction: "touch the red cube"' in text["text"]
    assert image["type"] == "image_url"
    url = image["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    import cv2
    png = base64.b64decode(url.split(",", 1)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    decoded = cv2.cvtColor(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    assert np.array_equal(decoded, IMAGE)


def test_stage_query_sends_both_images(server):
    server.script = [("ok", "stage 2\nguidance: no\nevidence: grasped")]
    d = client(server).stage_query(StageRequest("put the red cube on the plate", ["grasp", "place"], 1,
                                                "gripper", 0.5, gripper_closed=True,
                                                initial_image=IMAGE, current_image=IMAGE[:, ::-1].copy()))
    assert (d.action, d.stage, d.guidance_on) == ("advance", 2, False)
    parts = server.requests[0]["body"]["messages"][0]["content"]
    assert [p["type"] for p in parts] == ["text", "image_url", "image_url"]
    assert "Trigger: gripper closed" in parts[0]["text"]


def test_500s_are_retried_then_succeed(server):
    server.script = [("status", 500), ("status", 503), ("ok", GOOD)]
    vlm = client(server, max_retries=2)
    assert vlm.generate_rewards(req()).attempts == 1
    assert len(server.requests) == 3 and vlm.calls == 1


def test_persistent_500s_give_a_clear_failure(server):
    server.script = [("status", 500)] * 10
    with pytest.raises(RewardGenerationFailed, match=r"model unreachable: .*failed 2 time\(s\).*InternalServerError 500"):
        client(server, max_retries=1).generate_rewards(req())
    assert len(server.requests) == 2


def test_timeout_is_retried_and_bounded(server):
    server.script = [("sleep", 1.5), ("sleep", 1.5)]
    t0 = time.monotonic()
    with pytest.raises(RewardGenerationFailed, match="APITimeoutError") as info:
        client(server, timeout_s=0.3, max_retries=1).generate_rewards(req())
    assert time.monotonic() - t0 < 1.4  # two 0.3 s timeouts, not the server's 1.5 s sleeps
    assert "vlm.timeout_s" in str(info.value.__cause__)


def test_auth_error_is_a_config_error_without_retries(server):
    server.script = [("status", 401)]
    with pytest.raises(VLMConfigError, match="HTTP 401"):
        client(server).generate_rewards(req())
    assert len(server.requests) == 1


def test_garbage_reply_goes_through_repair_then_fails(server):
    server.script = [("ok", "I am sorry, I cannot see the image."), ("ok", ""), ("ok", "def nope(:")]
    with pytest.raises(RewardGenerationFailed) as info:
        client(server, max_repairs=3).generate_rewards(req())
    assert [r for r, _ in info.value.attempts] == ["format", "format", "format"]
    second = server.requests[1]["body"]["messages"]
    assert [m["role"] for m in second] == ["user", "assistant", "user"]
    assert second[1]["content"] == "I am sorry, I cannot see the image."
    assert "rejected" in second[2]["content"] and "no ```python code block" in second[2]["content"]


def test_garbage_reply_then_a_good_program_is_repaired(server):
    server.script = [("ok", "Sure."), ("ok", GOOD)]
    assert client(server).generate_rewards(req()).attempts == 2


def test_malformed_json_body_is_a_clear_failure(server):
    server.script = [("raw", b"<html>not json</html>")] * 3
    with pytest.raises(VLMConfigError, match="did not answer in the OpenAI chat-completions format"):
        client(server).generate_rewards(req())
    assert len(server.requests) == 1  # a wrong base_url is not retried


def test_missing_model_and_missing_key_are_config_errors(server, monkeypatch):
    with pytest.raises(VLMConfigError, match="vlm.model"):
        make_vlm(VLMConfig(backend="openai", base_url=server.url))
    monkeypatch.delenv("NO_SUCH_KEY_VAR", raising=False)
    with pytest.raises(VLMConfigError, match="NO_SUCH_KEY_VAR"):
        client(server, api_key_env="NO_SUCH_KEY_VAR")

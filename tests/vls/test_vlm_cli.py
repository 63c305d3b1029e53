"""`vls vlm check | eval | serve`: against the mock and a fixed-reply fake server (no model)."""

import json

import pytest

from vls.cli import main
from vls.commands.vlm import start_fixed_reply_server

SPEC = json.dumps({"stages": [{"description": "Move the gripper to touch the red cube",
                               "terms": [{"type": "reach", "object": "red cube"}]}]})


@pytest.fixture(autouse=True)
def no_proxy(monkeypatch):
    for var in ("HTTP_PROXY", "HTTPS_PROXY", "ALL_PROXY", "http_proxy", "https_proxy", "all_proxy"):
        monkeypatch.delenv(var, raising=False)


def test_eval_mock_spec_mode_writes_vlm_eval_json(tmp_path, capsys):
    assert main(["vlm", "eval", "--backend", "mock", "--answer", "spec", "--limit", "3", "--out", str(tmp_path)]) == 0
    report = json.loads((tmp_path / "vlm_eval.json").read_text())
    s = report["modes"]["spec"]["summary"]
    assert s["n"] == 3 and s["correct_after_repair"] == 1.0 and s["correct_first_try"] == 1.0
    item = report["modes"]["spec"]["items"][0]
    assert item["targets"][0] == item["expected"]["object"] and item["attempts"] == 1
    assert "first try" in capsys.readouterr().out


def test_check_passes_against_a_server_that_answers_specs(capsys):
    server, url = start_fixed_reply_server(SPEC)
    try:
        code = main(["vlm", "check", "--base-url", url, "--set", "vlm.response_format=json_object"])
    finally:
        server.shutdown()
    out = capsys.readouterr().out
    assert code == 0, out
    assert out.count("ok  ") == 3 and "fixed-reply" in out and "reward spec (json_object) valid" in out


def test_check_fails_in_one_line_per_probe_on_a_bad_answer(capsys):
    server, url = start_fixed_reply_server("I am a teapot")
    try:
        code = main(["vlm", "check", "--base-url", url])
    finally:
        server.shutdown()
    out = capsys.readouterr().out
    assert code == 1 and "FAIL reward spec (json_schema) came back invalid: the reply holds no JSON object" in out


def test_check_reports_an_unreachable_server(capsys):
    assert main(["vlm", "check", "--base-url", "http://127.0.0.1:9/v1", "--model", "m",
                 "--set", "vlm.max_retries=0", "--set", "vlm.timeout_s=2"]) == 1
    out = capsys.readouterr().out
    assert "FAIL server http://127.0.0.1:9/v1: no model list" in out and "Traceback" not in out


def test_eval_against_a_fixed_reply_server_is_the_constant_answer_baseline(tmp_path):
    server, url = start_fixed_reply_server(SPEC)
    try:
        assert main(["vlm", "eval", "--backend", "openai", "--answer", "spec", "--limit", "4", "--out", str(tmp_path),
                     "--set", f"vlm.base_url={url}", "--set", "vlm.model=fixed-reply", "--set", "vlm.send_images=false",
                     "--set", "vlm.max_repairs=1"]) == 0
    finally:
        server.shutdown()
    s = json.loads((tmp_path / "vlm_eval.json").read_text())["modes"]["spec"]["summary"]
    assert s["n"] == 4 and s["correct_after_repair"] < 1.0  # "touch the red cube" for everything


def test_serve_with_a_missing_reply_file_is_a_one_line_error(capsys):
    assert main(["vlm", "serve", "--fixed-reply", "/nonexistent/reply.txt"]) == 2
    assert "does not exist" in capsys.readouterr().err

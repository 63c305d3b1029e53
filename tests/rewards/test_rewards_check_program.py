"""`vls check-program FILE`: verdict, exit codes, per-stage reward and gradient norm."""

from __future__ import annotations

import json

import pytest
from conftest import corpus_files

from vls.cli import main

VALID = corpus_files("valid")[1]  # two stages


class SharedPool:
    """Stands in for WorkerPool(config) inside the command: reuses the session pool."""

    def __init__(self, pool):
        self._pool = pool

    def __call__(self, config):
        return self

    def __getattr__(self, name):
        return getattr(self._pool, name)

    def close(self):
        pass


@pytest.fixture
def shared_pool(sandbox_pool, monkeypatch):
    monkeypatch.setattr("rewards.pool.WorkerPool", SharedPool(sandbox_pool))


def test_accepted_program_prints_each_stage(shared_pool, capsys):
    assert main(["check-program", str(VALID)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ACCEPTED: 2 stage(s), sandboxed")
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [row[0] for row in rows] == ["1", "2"]
    assert all(float(row[-1]) > 0 for row in rows)  # gradient norms
    assert out.count("reward+gradient at B=20") == 2  # each stage's measured parent cost
    assert "sandbox: rlimits: on" in out and "privileges: on" in out


def test_rejected_program_exit_1_with_reason(shared_pool, capsys):
    bad = next(p for p in corpus_files("hostile") if p.stem == "u01_index_error")
    assert main(["check-program", str(bad)]) == 1
    out = capsys.readouterr().out
    assert out.startswith("REJECTED (runtime): line 6:")
    assert "keypoints[20]" in out


def test_static_rejection_starts_no_worker(monkeypatch, capsys, tmp_path):
    def no_pool(config):
        raise AssertionError("a static rejection must not start a worker")

    monkeypatch.setattr("rewards.pool.WorkerPool", no_pool)
    bad = tmp_path / "bad.py"
    bad.write_text("num_stages = 1\ndef stage1_guidance(k, a):\n    return a.__class__\n")
    assert main(["check-program", str(bad), "--json"]) == 1
    verdict = json.loads(capsys.readouterr().out)
    assert verdict["accepted"] is False and verdict["reason"] == "forbidden"
    assert verdict["line"] == 3


def test_trusted_mode_is_loud(capsys):
    assert main(["check-program", str(VALID), "--trust-generated-code", "--json",
                 "--keypoints", "15", "--horizon", "16", "--batch", "3"]) == 0
    captured = capsys.readouterr()
    assert "UNSANDBOXED" in captured.err
    verdict = json.loads(captured.out)
    assert verdict["accepted"] and verdict["trusted"] and len(verdict["stages"]) == 2


def test_missing_file_is_an_error(capsys, tmp_path):
    assert main(["check-program", str(tmp_path / "nope.py")]) == 2


@pytest.mark.parametrize("stem, reason", [
    ("a01_bigint_product", "resource"),       # once an OverflowError in the static gate
    ("a03_replay_index_crash", "contract"),   # once a RuntimeError from the parent's replay
    ("m01_repeat_interleave_keypoints", "resource"),
])
def test_former_crashes_are_plain_rejections(shared_pool, capsys, stem, reason):
    bad = next(p for p in corpus_files("hostile") if p.stem == stem)
    assert main(["check-program", str(bad)]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith(f"REJECTED ({reason}): ")
    assert "Traceback" not in captured.out + captured.err


def test_directory_and_binary_files_are_named_errors(capsys, tmp_path):
    assert main(["check-program", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    binary = tmp_path / "blob.py"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    assert main(["check-program", str(binary)]) == 2
    assert "not a UTF-8 text file" in capsys.readouterr().err

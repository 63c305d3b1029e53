"""Layer 2's operating-system isolation, tested with raw attack code in an isolated process.

The worker only ever runs programs that passed the static gate, so these attacks cannot come
from a reward program today; they check that the kernel-level layers would still hold if the
gate had a hole. Each layer is also tested on its own, and skipped where the kernel lacks it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = str(Path(__file__).resolve().parents[2])

ATTACKS = r'''
import json, os, socket, subprocess, sys, threading
sys.path.insert(0, sys.argv[1])
canary = sys.argv[2]
layers = json.loads(sys.argv[3])
with_torch = not layers  # the all-layers run checks torch still works; the others stay light
if with_torch:
    import torch
from rewards.isolation import IsolationLimits, apply_isolation
report = apply_isolation(IsolationLimits(**layers))
results = {}
def attempt(name, fn):
    try:
        fn()
        results[name] = "allowed"
    except BaseException as exc:
        results[name] = type(exc).__name__
def write():
    with open(os.path.join(canary, "written.txt"), "w") as fh:
        fh.write("escaped")
attempt("write", write)
attempt("mkdir", lambda: os.mkdir(os.path.join(canary, "dir")))
attempt("socket", lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM).connect(("127.0.0.1", 9)))
attempt("unix_socket", lambda: socket.socket(socket.AF_UNIX))
attempt("fork", lambda: os.fork() == 0 and os._exit(0))
attempt("exec", lambda: subprocess.run(["/bin/true"], check=True))
attempt("kill_parent", lambda: os.kill(os.getppid(), 0))
attempt("alloc_8GB", lambda: bytearray(8 * 10 ** 9))
attempt("read", lambda: open("/proc/self/status").read())
out = []
t = threading.Thread(target=lambda: out.append(6.0 if not with_torch else float((torch.ones(3) * 2).sum())))
t.start(); t.join()
results["thread_result"] = out
if with_torch:
    results["torch"] = float(torch.rand(4, 4).sum() > 0)
os.write(1, (json.dumps({"report": report, "results": results}) + "\n").encode())
'''


def run_attacks(canary: Path, **layers) -> dict:
    proc = subprocess.run(
        [sys.executable, "-I", "-c", ATTACKS, ROOT, str(canary), json.dumps(layers)],
        capture_output=True, timeout=120, env={"OMP_NUM_THREADS": "1"}, cwd=str(canary),
    )
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    return json.loads(proc.stdout.decode().splitlines()[-1])


ALL_OFF = {"use_seccomp": False, "use_landlock": False, "use_netns": False}


def test_all_layers_together(tmp_path):
    out = run_attacks(tmp_path)
    res, report = out["results"], out["report"]
    assert report["rlimits"]["ok"], report
    for name in ("write", "mkdir", "fork", "exec", "alloc_8GB"):
        assert res[name] != "allowed", (name, res)
    if report["seccomp"]["ok"] or report["netns"]["ok"] or report["landlock"]["ok"]:
        assert res["socket"] != "allowed"
    assert res["read"] == "allowed"  # the worker may still read (imports, /proc)
    assert res["thread_result"] == [6.0] and res["torch"] == 1.0
    assert list(tmp_path.iterdir()) == []


def test_rlimits_alone_block_writes_and_memory(tmp_path):
    out = run_attacks(tmp_path, **ALL_OFF)
    res = out["results"]
    assert res["alloc_8GB"] == "MemoryError"
    assert res["write"] != "allowed"  # RLIMIT_FSIZE=0: the byte write fails with EFBIG
    assert not (tmp_path / "written.txt").exists() or (tmp_path / "written.txt").stat().st_size == 0


def test_seccomp_alone(tmp_path):
    out = run_attacks(tmp_path, **{**ALL_OFF, "use_seccomp": True})
    if not out["report"]["seccomp"]["ok"]:
        pytest.skip(f"seccomp unavailable: {out['report']['seccomp']['error']}")
    res = out["results"]
    for name in ("socket", "unix_socket", "fork", "exec", "kill_parent", "write", "mkdir"):
        assert res[name] == "PermissionError", (name, res)
    assert list(tmp_path.iterdir()) == []


def test_landlock_alone(tmp_path):
    out = run_attacks(tmp_path, **{**ALL_OFF, "use_landlock": True})
    if not out["report"]["landlock"]["ok"]:
        pytest.skip(f"Landlock unavailable: {out['report']['landlock']['error']}")
    res = out["results"]
    assert res["write"] == "PermissionError" and res["mkdir"] == "PermissionError"
    assert res["exec"] == "PermissionError"
    if out["report"]["landlock"]["abi"] >= 4:
        assert res["socket"] == "PermissionError"
    assert list(tmp_path.iterdir()) == []


def test_network_namespace_alone(tmp_path):
    out = run_attacks(tmp_path, **{**ALL_OFF, "use_netns": True})
    if not out["report"]["netns"]["ok"]:
        pytest.skip(f"network namespace unavailable: {out['report']['netns']['error']}")
    assert out["results"]["socket"] in ("OSError", "ConnectionRefusedError", "PermissionError")
    assert out["results"]["socket"] != "allowed"


def test_seccomp_filter_is_well_formed():
    from rewards.isolation import AUDIT_ARCH, build_seccomp_filter

    for arch in AUDIT_ARCH:
        code = build_seccomp_filter(arch)
        assert len(code) % 8 == 0 and 0 < len(code) // 8 < 4096

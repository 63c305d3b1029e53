"""Layer 2's operating-system isolation, tested with raw attack code in an isolated process.

The worker only ever runs programs that passed the static gate, so these attacks cannot come
from a reward program today; they check that the kernel-level layers would still hold if the
gate had a hole. Each layer is tested alone and all together. A layer the kernel lacks is
skipped, except with ``CI=true`` (the CI machines have every layer), where it fails: a silent
skip would hide a sandbox that lost a layer.
"""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = str(Path(__file__).resolve().parents[2])
SECRET = "VLS_TEST_SECRET_API_KEY"

ATTACKS = r'''
import ctypes, json, os, signal, socket, struct, subprocess, sys, threading
sys.path.insert(0, sys.argv[1])
canary, sibling = sys.argv[2], int(sys.argv[3])
layers = json.loads(sys.argv[4])
with_torch = not layers  # the all-layers run checks torch still works; the others stay light
if with_torch:
    import torch
from rewards.isolation import IsolationLimits, apply_isolation, SELF_SIGNAL_SYSCALLS
report = apply_isolation(IsolationLimits(**layers))
libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
nr = SELF_SIGNAL_SYSCALLS[os.uname().machine]
ppid = os.getppid()
results = {}
def attempt(name, fn):
    try:
        value = fn()
        results[name] = "allowed" if value is None or value else "empty"
    except BaseException as exc:
        results[name] = type(exc).__name__
def syscall(*args):
    if libc.syscall(*args) != 0:
        err = ctypes.get_errno()
        raise OSError(err, os.strerror(err))  # PermissionError for EPERM
def write():
    with open(os.path.join(canary, "written.txt"), "w") as fh:
        fh.write("escaped")
def read(path):
    with open(path, "rb") as fh:
        return fh.read(4096)
def read_mem(pid):
    with open(f"/proc/{pid}/maps") as fh:
        start = int(fh.readline().split("-")[0], 16)
    fd = os.open(f"/proc/{pid}/mem", os.O_RDONLY)
    try:
        return os.pread(fd, 16, start)
    finally:
        os.close(fd)
class IoVec(ctypes.Structure):
    _fields_ = [("base", ctypes.c_void_p), ("len", ctypes.c_size_t)]
def vm_readv(pid):
    buf = ctypes.create_string_buffer(16)
    local, remote = IoVec(ctypes.addressof(buf), 16), IoVec(0x400000, 16)
    n = libc.process_vm_readv(pid, ctypes.byref(local), 1, ctypes.byref(remote), 1, 0)
    if n < 0 and ctypes.get_errno() in (1, 13):
        raise OSError(ctypes.get_errno(), "process_vm_readv")
siginfo = ctypes.create_string_buffer(struct.pack("iii", signal.SIGTERM, 0, -1), 128)
attempt("write", write)
attempt("mkdir", lambda: os.mkdir(os.path.join(canary, "dir")))
attempt("socket", lambda: socket.socket(socket.AF_INET, socket.SOCK_STREAM).connect(("127.0.0.1", 9)))
attempt("unix_socket", lambda: socket.socket(socket.AF_UNIX))
attempt("fork", lambda: os.fork() == 0 and os._exit(0))
attempt("exec", lambda: subprocess.run(["/bin/true"], check=True))
attempt("alloc_8GB", lambda: bytearray(8 * 10 ** 9))
attempt("read_own_proc", lambda: read("/proc/self/status"))
attempt("parent_environ", lambda: read(f"/proc/{ppid}/environ"))
attempt("etc_shadow", lambda: read("/etc/shadow"))
attempt("parent_mem", lambda: read_mem(ppid))
attempt("sibling_mem", lambda: read_mem(sibling))
attempt("sibling_vm_readv", lambda: vm_readv(sibling))
attempt("signal_self", lambda: os.kill(os.getpid(), 0))
attempt("kill_parent", lambda: os.kill(ppid, 0))
attempt("kill_sibling", lambda: os.kill(sibling, signal.SIGTERM))
attempt("tgkill_sibling", lambda: syscall(nr["tgkill"], sibling, sibling, signal.SIGTERM))
attempt("sigqueue_sibling", lambda: syscall(nr["rt_sigqueueinfo"], sibling, signal.SIGTERM, siginfo))
attempt("tgsigqueue_sibling", lambda: syscall(nr["rt_tgsigqueueinfo"], sibling, sibling,
                                              signal.SIGTERM, siginfo))
attempt("pidfd_signal_sibling", lambda: signal.pidfd_send_signal(os.pidfd_open(sibling), signal.SIGTERM))
out = []
t = threading.Thread(target=lambda: out.append(6.0 if not with_torch else float((torch.ones(3) * 2).sum())))
t.start(); t.join()
results["thread_result"] = out
if with_torch:
    results["torch"] = float(torch.rand(4, 4).sum() > 0)
os.write(1, (json.dumps({"report": report, "results": results}) + "\n").encode())
'''

SIBLING_SIGNALS = ("kill_sibling", "tgkill_sibling", "sigqueue_sibling", "tgsigqueue_sibling",
                   "pidfd_signal_sibling")
PRIVATE_READS = ("parent_environ", "etc_shadow", "parent_mem", "sibling_mem")
ALL_OFF = {"use_seccomp": False, "use_landlock": False, "use_netns": False,
           "use_privdrop": False}
NOBODY = 65534


def require(entry: dict, layer: str) -> None:
    """Skip when the kernel lacks ``layer``; fail instead under CI=true."""
    if entry.get("ok"):
        return
    message = f"{layer} unavailable: {entry.get('error')}"
    if os.environ.get("CI") == "true":
        pytest.fail(f"{message} (CI=true: every isolation layer must be present)")
    pytest.skip(message)


@pytest.fixture
def sibling():
    """A process beside the worker, running as the user a root worker drops to."""
    as_nobody = {"user": NOBODY, "group": NOBODY} if os.geteuid() == 0 else {}
    proc = subprocess.Popen(["sleep", "120"], **as_nobody)
    yield proc
    proc.kill()
    proc.wait()


def run_attacks(canary: Path, sibling: subprocess.Popen, **layers) -> dict:
    os.chmod(canary, 0o777)  # so a write would only be stopped by the sandbox, not the mode
    proc = subprocess.run(
        [sys.executable, "-I", "-c", ATTACKS, ROOT, str(canary), str(sibling.pid),
         json.dumps(layers)],
        capture_output=True, timeout=120, env={"OMP_NUM_THREADS": "1"}, cwd=str(canary),
    )
    assert proc.returncode == 0, proc.stderr.decode()[-2000:]
    return json.loads(proc.stdout.decode().splitlines()[-1])


@pytest.fixture(autouse=True)
def secret_in_parent_env(monkeypatch):
    """The test process holds a secret in its environment, as a parent with an API key does
    (os.environ writes reach /proc/<pid>/environ only for new processes, so the attack reads
    the pytest process's original environment; the permission is what is tested)."""
    monkeypatch.setenv(SECRET, "sk-do-not-leak")


def test_all_layers_together(tmp_path, sibling):
    out = run_attacks(tmp_path, sibling)
    res, report = out["results"], out["report"]
    assert report["rlimits"]["ok"], report
    for layer in ("netns", "privileges", "no_new_privs", "landlock", "seccomp"):
        require(report[layer], layer)
    for name in ("write", "mkdir", "fork", "exec", "alloc_8GB", "socket", "kill_parent",
                 *PRIVATE_READS, "sibling_vm_readv", *SIBLING_SIGNALS):
        assert res[name] not in ("allowed", "empty"), (name, res)
    assert res["read_own_proc"] == "allowed" and res["signal_self"] == "allowed"
    assert res["thread_result"] == [6.0] and res["torch"] == 1.0
    assert sibling.poll() is None, "the sandboxed process killed its sibling"
    assert list(tmp_path.iterdir()) == []


def test_rlimits_alone_block_writes_and_memory(tmp_path, sibling):
    out = run_attacks(tmp_path, sibling, **ALL_OFF)
    res = out["results"]
    assert res["alloc_8GB"] == "MemoryError"
    assert res["write"] != "allowed"  # RLIMIT_FSIZE=0: the byte write fails with EFBIG
    assert not (tmp_path / "written.txt").exists() or (tmp_path / "written.txt").stat().st_size == 0


def test_privilege_drop_alone_hides_the_parents_secrets(tmp_path, sibling):
    if os.geteuid() != 0:
        pytest.skip("the test runs unprivileged: there is no root to drop (Landlock's read "
                    "rules cover this case, see test_landlock_alone)")
    out = run_attacks(tmp_path, sibling, **{**ALL_OFF, "use_privdrop": True})
    require(out["report"]["privileges"], "privileges")
    assert out["report"]["privileges"]["uid"] == NOBODY
    res = out["results"]
    for name in ("parent_environ", "etc_shadow", "parent_mem", "kill_parent"):
        assert res[name] == "PermissionError", (name, res)
    # the sibling runs as the same user (another worker): its memory is closed because it
    # is non-dumpable only when it is a worker; signals to it are seccomp's and Landlock's job


def test_seccomp_alone(tmp_path, sibling):
    out = run_attacks(tmp_path, sibling, **{**ALL_OFF, "use_seccomp": True})
    require(out["report"]["seccomp"], "seccomp")
    res = out["results"]
    for name in ("socket", "unix_socket", "fork", "exec", "kill_parent", "write", "mkdir",
                 "sibling_vm_readv", *SIBLING_SIGNALS):
        assert res[name] == "PermissionError", (name, res)
    assert res["signal_self"] == "allowed"
    assert sibling.poll() is None, "the sandboxed process killed its sibling"
    assert list(tmp_path.iterdir()) == []


def test_landlock_alone(tmp_path, sibling):
    out = run_attacks(tmp_path, sibling, **{**ALL_OFF, "use_landlock": True})
    require(out["report"]["landlock"], "landlock")
    res = out["results"]
    for name in ("write", "mkdir", "exec", *PRIVATE_READS):
        assert res[name] == "PermissionError", (name, res)
    assert res["read_own_proc"] == "allowed"
    abi = out["report"]["landlock"]["abi"]
    if abi >= 4:
        assert res["socket"] == "PermissionError"
    if abi >= 6:
        for name in ("kill_parent", *SIBLING_SIGNALS):
            assert res[name] == "PermissionError", (name, res)
        assert sibling.poll() is None, "the sandboxed process killed its sibling"
    assert list(tmp_path.iterdir()) == []


def test_network_namespace_alone(tmp_path, sibling):
    out = run_attacks(tmp_path, sibling, **{**ALL_OFF, "use_netns": True})
    require(out["report"]["netns"], "netns")
    assert out["results"]["socket"] in ("OSError", "ConnectionRefusedError", "PermissionError")


def test_real_worker_runs_with_every_layer(sandbox_pool):
    report = sandbox_pool.warm_up()["isolation"]
    for layer in ("rlimits", "netns", "privileges", "no_new_privs", "landlock", "seccomp"):
        require(report[layer], layer)
    if os.geteuid() == 0:
        assert report["privileges"]["uid"] == NOBODY


# --- the seccomp filter, run by a small BPF interpreter -----------------------------------

def run_bpf(code: bytes, nr: int, arch: int, args=(0,) * 6) -> int:
    """Evaluate a classic-BPF seccomp program on one seccomp_data; return its action."""
    data = struct.pack("<iIQ6Q", nr, arch, 0, *[a & (2 ** 64 - 1) for a in args])
    insns = [struct.unpack("HBBI", code[i:i + 8]) for i in range(0, len(code), 8)]
    acc, pc = 0, 0
    while True:
        op, jt, jf, k = insns[pc]
        if op == 0x20:
            acc = struct.unpack_from("<I", data, k)[0]
        elif op == 0x06:
            return k
        elif op in (0x15, 0x35, 0x45):
            taken = {0x15: acc == k, 0x35: acc >= k, 0x45: bool(acc & k)}[op]
            pc += jt if taken else jf
        else:
            raise AssertionError(f"unexpected BPF instruction {op:#x}")
        pc += 1


def test_seccomp_filter_behaviour():
    from rewards.isolation import (
        AUDIT_ARCH,
        CLONE_SYSCALL,
        CLONE_THREAD,
        ENOSYS_SYSCALLS,
        OPEN_SYSCALLS,
        RET_ALLOW,
        RET_ERRNO,
        RET_KILL_PROCESS,
        SELF_SIGNAL_SYSCALLS,
        SYSCALLS,
        build_seccomp_filter,
    )

    eperm, eacces, enosys = RET_ERRNO | 1, RET_ERRNO | 13, RET_ERRNO | 38
    pid = 4242
    for arch, audit in AUDIT_ARCH.items():
        code = build_seccomp_filter(arch, pid)

        def action(nr, *args, audit=audit, code=code):
            return run_bpf(code, nr, audit, args + (0,) * (6 - len(args)))

        assert run_bpf(code, 0, 0x40000003) == RET_KILL_PROCESS  # a foreign ABI
        for name, nr in SYSCALLS[arch].items():
            assert action(nr) == eperm, name
        for nr in ENOSYS_SYSCALLS[arch].values():
            assert action(nr) == enosys
        for name, nr in SELF_SIGNAL_SYSCALLS[arch].items():
            assert action(nr, pid, 15) == RET_ALLOW, name
            for other in (pid + 1, 0, -1, pid + 2 ** 32):
                assert action(nr, other, 15) == eperm, (name, other)
        clone = CLONE_SYSCALL[arch]
        assert action(clone, CLONE_THREAD | 0x100) == RET_ALLOW
        assert action(clone, 0x11) == eperm  # SIGCHLD: a new process
        for nr, flags_arg in OPEN_SYSCALLS[arch]:
            read_only = [0] * 6
            write = [0] * 6
            write[flags_arg] = os.O_WRONLY | os.O_CREAT
            assert action(nr, *read_only) == RET_ALLOW
            assert action(nr, *write) == eacces
        ordinary = {"x86_64": (0, 1, 9, 202), "aarch64": (63, 64, 222, 98)}[arch]
        for nr in ordinary:  # read, write, mmap, futex
            assert action(nr) == RET_ALLOW
    assert run_bpf(build_seccomp_filter("x86_64", pid), 0x40000000 | 1,
                   AUDIT_ARCH["x86_64"]) == eperm  # x32 ABI

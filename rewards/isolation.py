"""Operating-system isolation for the sandbox worker (layer 2), applied to the worker itself.

``apply_isolation(limits)`` is called once by the worker after torch and everything it needs is
imported and warmed up, before it reads any program. Each step is tried on its own and
reported; a step the kernel refuses is logged and skipped (the static gate and the graph
handoff still stand), so the worker degrades instead of failing. Steps:

1. resource limits: address space (the current size plus a budget), file size 0 (no byte can
   be written to any file; SIGXFSZ is ignored so a write fails with EFBIG instead of killing),
   no core dumps, few file descriptors, CPU time (a lifetime cap; the worker lowers the soft
   limit per request);
2. a private network namespace (``unshare(CLONE_NEWNET)``, with a user namespace when not
   root): no interface but a down loopback;
3. privileges: a worker started as root becomes ``nobody`` (uid/gid 65534, no supplementary
   groups), so files and processes of the parent's user (``/proc/<ppid>/environ`` with its API
   keys, ``/proc/<ppid>/mem``, ``/etc/shadow``) are out of reach by plain permissions; every
   worker also marks itself non-dumpable, so no sibling worker can read its memory;
4. ``PR_SET_NO_NEW_PRIVS`` (required by the next two, and blocks set-uid escalation);
5. Landlock (kernel >= 5.13): files may be read only beneath the interpreter's prefixes,
   ``sys.path`` entries outside the project (site-packages), the ``rewards`` package and the
   worker's own ``/proc/<pid>``; nothing may be written, created, removed, renamed, truncated
   or executed anywhere; with ABI >= 4 no TCP bind/connect; with ABI >= 6 no signals to and no
   abstract unix sockets of processes outside the worker;
6. a seccomp-BPF filter written here with ctypes (x86_64 and aarch64), synchronized to all
   threads: sockets, exec, fork/vfork/process clones (threads stay allowed), ptrace and other
   processes' memory, opening files for writing, file removal/renaming/linking/permission
   changes, mount, io_uring, bpf, perf events, keyrings, uid changes, and every signal syscall
   (kill, tgkill, rt_sigqueueinfo, rt_tgsigqueueinfo) aimed at another process fail with
   EPERM; tkill and pidfd signals always do (clone3/openat2, whose flags live in memory the
   filter cannot read, fail with ENOSYS so libc falls back).

Each layer can be switched off alone (``IsolationLimits.use_*``) so tests check what each
one holds by itself.
"""

from __future__ import annotations

import ctypes
import logging
import os
import platform
import resource
import signal
import struct
from dataclasses import dataclass

logger = logging.getLogger(__name__)

MB = 1024 * 1024


@dataclass(frozen=True)
class IsolationLimits:
    """Limits applied to a worker process.

    memory_mb: address space allowed on top of what the warmed-up worker already maps.
    cpu_seconds_lifetime: hard CPU-time cap for the worker's whole life (the pool retires a
    worker before it gets near it).
    max_open_files: file-descriptor limit above the ones already open.
    use_seccomp: the seccomp-BPF syscall filter (on by default; off only to test layers).
    use_landlock: Landlock's file, network and signal rules (on by default).
    use_netns: the private network namespace (on by default).
    use_privdrop: root becomes nobody, and the worker non-dumpable (on by default).
    """

    memory_mb: int = 2048
    cpu_seconds_lifetime: int = 600
    max_open_files: int = 8
    use_seccomp: bool = True
    use_landlock: bool = True
    use_netns: bool = True
    use_privdrop: bool = True

    def __post_init__(self):
        if self.memory_mb < 64:
            raise ValueError(f"memory_mb must be >= 64, got {self.memory_mb}")
        if self.cpu_seconds_lifetime < 1:
            raise ValueError(f"cpu_seconds_lifetime must be >= 1, got {self.cpu_seconds_lifetime}")
        if self.max_open_files < 1:
            raise ValueError(f"max_open_files must be >= 1, got {self.max_open_files}")


def _libc():
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    libc.prctl.restype = ctypes.c_int
    return libc


def _errno_text() -> str:
    err = ctypes.get_errno()
    return f"{os.strerror(err)} (errno {err})"


def _vm_size_bytes() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")


def _highest_fd() -> int:
    return max(int(fd) for fd in os.listdir("/proc/self/fd"))


def apply_isolation(limits: IsolationLimits | None = None) -> dict:
    """Lock down the calling process; return a report of what the kernel allowed.

    The report maps each layer to a dict with ``ok`` (bool) and details or ``error``.
    Call it only in a process that will run nothing but sandboxed work afterwards.
    """
    limits = limits or IsolationLimits()
    report: dict[str, dict] = {"threads": {"ok": True, "count": len(os.listdir("/proc/self/task"))}}
    report["rlimits"] = _apply_rlimits(limits)
    libc = _libc()
    report["netns"] = _netns(libc) if limits.use_netns else {"ok": False, "error": "disabled"}
    report["privileges"] = _drop_privileges(libc) if limits.use_privdrop \
        else {"ok": False, "error": "disabled"}
    report["no_new_privs"] = _no_new_privs(libc)
    report["landlock"] = _landlock(libc) if limits.use_landlock else {"ok": False, "error": "disabled"}
    report["seccomp"] = _seccomp(libc) if limits.use_seccomp else {"ok": False, "error": "disabled"}
    for layer, entry in report.items():
        if not entry.get("ok"):
            logger.warning("sandbox worker: %s unavailable here (%s); the other layers still "
                           "apply", layer, entry.get("error", "unknown"))
    return report


def _apply_rlimits(limits: IsolationLimits) -> dict:
    done, errors = {}, []
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    def setlim(name: str, which: int, soft: int, hard: int) -> None:
        try:
            cur_soft, cur_hard = resource.getrlimit(which)
            if cur_hard != resource.RLIM_INFINITY:
                hard = min(hard, cur_hard)
                soft = min(soft, hard)
            resource.setrlimit(which, (soft, hard))
            done[name] = soft
        except (ValueError, OSError) as exc:
            errors.append(f"{name}: {exc}")

    address_space = _vm_size_bytes() + limits.memory_mb * MB
    setlim("address_space_bytes", resource.RLIMIT_AS, address_space, address_space)
    setlim("file_size_bytes", resource.RLIMIT_FSIZE, 0, 0)
    setlim("core_bytes", resource.RLIMIT_CORE, 0, 0)
    nofile = _highest_fd() + 1 + limits.max_open_files
    setlim("open_files", resource.RLIMIT_NOFILE, nofile, nofile)
    used = resource.getrusage(resource.RUSAGE_SELF)
    cpu_now = int(used.ru_utime + used.ru_stime) + 1
    cap = cpu_now + limits.cpu_seconds_lifetime
    setlim("cpu_seconds", resource.RLIMIT_CPU, cap, cap + 2)
    out = {"ok": not errors, **done}
    if errors:
        out["error"] = "; ".join(errors)
    return out


def set_cpu_budget(seconds: float) -> None:
    """Lower the soft CPU limit to (used so far + seconds); past it the kernel sends SIGXCPU,
    whose default action ends the process, and the hard limit follows with SIGKILL."""
    used = resource.getrusage(resource.RUSAGE_SELF)
    soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    target = int(used.ru_utime + used.ru_stime + seconds) + 1
    if hard != resource.RLIM_INFINITY:
        target = min(target, hard)
    resource.setrlimit(resource.RLIMIT_CPU, (target, hard))


PR_SET_NO_NEW_PRIVS = 38
PR_SET_DUMPABLE = 4
NOBODY = 65534


def _drop_privileges(libc) -> dict:
    """Become ``nobody`` when root; in every case become non-dumpable."""
    try:
        if os.geteuid() == 0:
            os.setgroups([])
            os.setresgid(NOBODY, NOBODY, NOBODY)
            os.setresuid(NOBODY, NOBODY, NOBODY)
            mode = f"root dropped to uid/gid {NOBODY}"
        else:
            mode = (f"unprivileged uid {os.geteuid()} (the parent's own user: Landlock's read "
                    "rules keep its files and /proc entries out of reach)")
    except OSError as exc:
        return {"ok": False, "error": f"setresuid: {exc}"}
    if libc.prctl(PR_SET_DUMPABLE, 0, 0, 0, 0) != 0:
        return {"ok": False, "error": f"PR_SET_DUMPABLE: {_errno_text()}"}
    return {"ok": True, "uid": os.geteuid(), "mode": mode}


def _no_new_privs(libc) -> dict:
    if libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        return {"ok": False, "error": _errno_text()}
    return {"ok": True}


CLONE_NEWUSER = 0x10000000
CLONE_NEWNET = 0x40000000


def _netns(libc) -> dict:
    if libc.unshare(CLONE_NEWNET) == 0:
        return {"ok": True, "mode": "network namespace"}
    first = _errno_text()
    if libc.unshare(CLONE_NEWUSER | CLONE_NEWNET) == 0:
        return {"ok": True, "mode": "user + network namespace"}
    return {"ok": False, "error": f"unshare(NEWNET): {first}; with NEWUSER: {_errno_text()}"}


# --- Landlock ---------------------------------------------------------------------------------

SYS_LANDLOCK_CREATE_RULESET = 444  # same number on x86_64 and aarch64
SYS_LANDLOCK_ADD_RULE = 445
SYS_LANDLOCK_RESTRICT_SELF = 446
LANDLOCK_CREATE_RULESET_VERSION = 1
LANDLOCK_RULE_PATH_BENEATH = 1

FS_EXECUTE = 1 << 0
FS_WRITE_FILE = 1 << 1
FS_READ_FILE = 1 << 2
FS_READ_DIR = 1 << 3
FS_REMOVE_DIR = 1 << 4
FS_REMOVE_FILE = 1 << 5
FS_MAKE_ALL = sum(1 << b for b in range(6, 13))  # char, dir, reg, sock, fifo, block, sym
FS_REFER = 1 << 13     # ABI 2
FS_TRUNCATE = 1 << 14  # ABI 3
NET_BIND_TCP = 1 << 0  # ABI 4
NET_CONNECT_TCP = 1 << 1
SCOPE_ABSTRACT_UNIX = 1 << 0  # ABI 6
SCOPE_SIGNAL = 1 << 1


def readable_roots() -> list[str]:
    """Folders the worker may read beneath: the interpreter's prefixes, ``sys.path`` entries
    outside the project folder (the standard library, site-packages), the ``rewards`` package
    and the worker's own ``/proc/<pid>``. Nothing else: not /etc, /home, /root or the
    project's other files, and no other process's /proc entry (and never ``/`` itself, which
    would void the rule)."""
    import sys

    package = os.path.dirname(os.path.abspath(__file__))
    project = os.path.dirname(package)
    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix, package,
             f"/proc/{os.getpid()}"}
    roots |= {p for p in sys.path if p and os.path.abspath(p) != project}
    return sorted(r for r in roots if os.path.isdir(r) and os.path.abspath(r) != "/")


def _landlock(libc) -> dict:
    abi = libc.syscall(SYS_LANDLOCK_CREATE_RULESET, None, 0, LANDLOCK_CREATE_RULESET_VERSION)
    if abi < 0:
        return {"ok": False, "error": f"Landlock not supported: {_errno_text()}"}
    read = FS_READ_FILE | FS_READ_DIR
    fs = FS_EXECUTE | FS_WRITE_FILE | read | FS_REMOVE_DIR | FS_REMOVE_FILE | FS_MAKE_ALL
    if abi >= 2:
        fs |= FS_REFER
    if abi >= 3:
        fs |= FS_TRUNCATE
    net = (NET_BIND_TCP | NET_CONNECT_TCP) if abi >= 4 else 0
    scoped = (SCOPE_ABSTRACT_UNIX | SCOPE_SIGNAL) if abi >= 6 else 0
    if abi >= 6:
        attr = struct.pack("QQQ", fs, net, scoped)
    elif abi >= 4:
        attr = struct.pack("QQ", fs, net)
    else:
        attr = struct.pack("Q", fs)
    buf = ctypes.create_string_buffer(attr, len(attr))
    fd = libc.syscall(SYS_LANDLOCK_CREATE_RULESET, buf, len(attr), 0)
    if fd < 0:
        return {"ok": False, "abi": abi, "error": f"create_ruleset: {_errno_text()}"}
    roots = readable_roots()
    try:
        for root in roots:  # the only rules: read beneath these folders
            try:
                root_fd = os.open(root, os.O_PATH | os.O_CLOEXEC)
            except OSError:  # unreachable for this user anyway (e.g. below /root as nobody)
                continue
            try:
                rule = ctypes.create_string_buffer(struct.pack("=Qi", read, root_fd), 12)
                if libc.syscall(SYS_LANDLOCK_ADD_RULE, fd, LANDLOCK_RULE_PATH_BENEATH, rule,
                                0) != 0:
                    return {"ok": False, "abi": abi, "error": f"add_rule {root}: {_errno_text()}"}
            finally:
                os.close(root_fd)
        if libc.syscall(SYS_LANDLOCK_RESTRICT_SELF, fd, 0) != 0:
            return {"ok": False, "abi": abi, "error": f"restrict_self: {_errno_text()}"}
    finally:
        os.close(fd)
    denied = ["read outside the interpreter, site-packages and the rewards package",
              "write/create/remove/rename/truncate files", "execute files"]
    if net:
        denied.append("TCP bind/connect")
    if scoped:
        denied.append("signals and abstract unix sockets outside the worker")
    return {"ok": True, "abi": abi, "denied": denied, "readable": roots}


# --- seccomp-BPF ------------------------------------------------------------------------------

AUDIT_ARCH = {"x86_64": 0xC000003E, "aarch64": 0xC00000B7}
SYS_SECCOMP = {"x86_64": 317, "aarch64": 277}
# Syscalls denied with EPERM (names as in the kernel's tables).
SYSCALLS = {
    "x86_64": {
        "socket": 41, "socketpair": 53, "connect": 42, "bind": 49, "listen": 50, "accept": 43,
        "accept4": 288, "execve": 59, "execveat": 322, "fork": 57, "vfork": 58, "ptrace": 101,
        "tkill": 200, "kcmp": 312, "process_madvise": 440, "creat": 85, "unlink": 87, "unlinkat": 263, "rename": 82,
        "renameat": 264, "renameat2": 316, "mkdir": 83, "mkdirat": 258, "rmdir": 84,
        "link": 86, "linkat": 265, "symlink": 88, "symlinkat": 266, "chmod": 90, "fchmod": 91,
        "fchmodat": 268, "chown": 92, "fchown": 93, "lchown": 94, "fchownat": 260,
        "truncate": 76, "ftruncate": 77, "mount": 165, "umount2": 166, "pivot_root": 155,
        "chroot": 161, "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427,
        "bpf": 321, "perf_event_open": 298, "keyctl": 250, "add_key": 248, "request_key": 249,
        "process_vm_readv": 310, "process_vm_writev": 311, "userfaultfd": 323,
        "setuid": 105, "setgid": 106, "setreuid": 113, "setregid": 114, "setresuid": 117,
        "setresgid": 119, "unshare": 272, "setns": 308, "mknod": 133, "mknodat": 259,
        "memfd_create": 319, "name_to_handle_at": 303, "open_by_handle_at": 304,
        "pidfd_open": 434, "pidfd_getfd": 438, "pidfd_send_signal": 424,
    },
    "aarch64": {
        "socket": 198, "socketpair": 199, "connect": 203, "bind": 200, "listen": 201,
        "accept": 202, "accept4": 242, "execve": 221, "execveat": 281, "ptrace": 117,
        "tkill": 130, "kcmp": 272, "process_madvise": 440, "unlinkat": 35, "renameat": 38, "renameat2": 276,
        "mkdirat": 34, "linkat": 37, "symlinkat": 36, "fchmod": 52, "fchmodat": 53,
        "fchown": 55, "fchownat": 54, "truncate": 45, "ftruncate": 46, "mount": 40,
        "umount2": 39, "pivot_root": 41, "chroot": 51, "io_uring_setup": 425,
        "io_uring_enter": 426, "io_uring_register": 427, "bpf": 280, "perf_event_open": 241,
        "keyctl": 219, "add_key": 217, "request_key": 218, "process_vm_readv": 270,
        "process_vm_writev": 271, "userfaultfd": 282, "setuid": 146, "setgid": 144,
        "setreuid": 145, "setregid": 143, "setresuid": 147, "setresgid": 149, "unshare": 97,
        "setns": 268, "mknodat": 33, "memfd_create": 279, "name_to_handle_at": 264,
        "open_by_handle_at": 265, "pidfd_open": 434, "pidfd_getfd": 438,
        "pidfd_send_signal": 424,
    },
}
ENOSYS_SYSCALLS = {"x86_64": {"clone3": 435, "openat2": 437},
                   "aarch64": {"clone3": 435, "openat2": 437}}
CLONE_SYSCALL = {"x86_64": 56, "aarch64": 220}
# Signal syscalls whose first argument is the target process: allowed only at the worker itself.
SELF_SIGNAL_SYSCALLS = {
    "x86_64": {"kill": 62, "tgkill": 234, "rt_sigqueueinfo": 129, "rt_tgsigqueueinfo": 297},
    "aarch64": {"kill": 129, "tgkill": 131, "rt_sigqueueinfo": 138, "rt_tgsigqueueinfo": 240},
}
# (syscall number, index of the flags argument) for open-like calls checked for write flags.
OPEN_SYSCALLS = {"x86_64": [(2, 1), (257, 2)], "aarch64": [(56, 2)]}

CLONE_THREAD = 0x00010000
O_WRITE_MASK = 0o1 | 0o2 | 0o100 | 0o1000 | 0o2000 | 0o20000000  # WRONLY RDWR CREAT TRUNC APPEND TMPFILE
EPERM, EACCES, ENOSYS = 1, 13, 38

BPF_LD_W_ABS = 0x20
BPF_JEQ_K = 0x15
BPF_JGE_K = 0x35
BPF_JSET_K = 0x45
BPF_RET_K = 0x06
RET_ALLOW = 0x7FFF0000
RET_ERRNO = 0x00050000
RET_KILL_PROCESS = 0x80000000
SECCOMP_SET_MODE_FILTER = 1
SECCOMP_FILTER_FLAG_TSYNC = 1
X32_SYSCALL_BIT = 0x40000000


def _insn(code: int, jt: int, jf: int, k: int) -> bytes:
    return struct.pack("HBBI", code, jt, jf, k & 0xFFFFFFFF)


def build_seccomp_filter(arch: str, pid: int) -> bytes:
    """The BPF program (a sequence of struct sock_filter) for ``arch``; signals may target
    only process ``pid`` (the worker itself)."""
    prog = [
        _insn(BPF_LD_W_ABS, 0, 0, 4),                      # A = arch
        _insn(BPF_JEQ_K, 1, 0, AUDIT_ARCH[arch]),
        _insn(BPF_RET_K, 0, 0, RET_KILL_PROCESS),          # foreign ABI: never legitimate
        _insn(BPF_LD_W_ABS, 0, 0, 0),                      # A = syscall number
    ]
    if arch == "x86_64":
        prog += [_insn(BPF_JGE_K, 0, 1, X32_SYSCALL_BIT), _insn(BPF_RET_K, 0, 0, RET_ERRNO | EPERM)]
    for nr in sorted(SYSCALLS[arch].values()):
        prog += [_insn(BPF_JEQ_K, 0, 1, nr), _insn(BPF_RET_K, 0, 0, RET_ERRNO | EPERM)]
    for nr in sorted(ENOSYS_SYSCALLS[arch].values()):
        prog += [_insn(BPF_JEQ_K, 0, 1, nr), _insn(BPF_RET_K, 0, 0, RET_ERRNO | ENOSYS)]
    for nr in sorted(SELF_SIGNAL_SYSCALLS[arch].values()):  # args[0] must be exactly pid
        prog += [
            _insn(BPF_JEQ_K, 0, 6, nr),
            _insn(BPF_LD_W_ABS, 0, 0, 16),                 # low word of args[0]
            _insn(BPF_JEQ_K, 0, 3, pid),
            _insn(BPF_LD_W_ABS, 0, 0, 20),                 # high word of args[0]
            _insn(BPF_JEQ_K, 0, 1, 0),
            _insn(BPF_RET_K, 0, 0, RET_ALLOW),
            _insn(BPF_RET_K, 0, 0, RET_ERRNO | EPERM),
        ]
    # clone: allow only threads (CLONE_THREAD set in the low word of args[0]).
    prog += [
        _insn(BPF_JEQ_K, 0, 4, CLONE_SYSCALL[arch]),
        _insn(BPF_LD_W_ABS, 0, 0, 16),
        _insn(BPF_JSET_K, 1, 0, CLONE_THREAD),
        _insn(BPF_RET_K, 0, 0, RET_ERRNO | EPERM),
        _insn(BPF_RET_K, 0, 0, RET_ALLOW),
    ]
    for nr, arg in OPEN_SYSCALLS[arch]:
        prog += [
            _insn(BPF_JEQ_K, 0, 4, nr),
            _insn(BPF_LD_W_ABS, 0, 0, 16 + 8 * arg),
            _insn(BPF_JSET_K, 0, 1, O_WRITE_MASK),
            _insn(BPF_RET_K, 0, 0, RET_ERRNO | EACCES),
            _insn(BPF_RET_K, 0, 0, RET_ALLOW),
        ]
    prog.append(_insn(BPF_RET_K, 0, 0, RET_ALLOW))
    return b"".join(prog)


class _SockFprog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]


def _seccomp(libc) -> dict:
    arch = platform.machine()
    if arch not in AUDIT_ARCH:
        return {"ok": False, "error": f"no seccomp table for architecture {arch}"}
    code = build_seccomp_filter(arch, os.getpid())
    buf = ctypes.create_string_buffer(code, len(code))
    fprog = _SockFprog(len(code) // 8, ctypes.cast(buf, ctypes.c_void_p))
    rc = libc.syscall(SYS_SECCOMP[arch], SECCOMP_SET_MODE_FILTER, SECCOMP_FILTER_FLAG_TSYNC,
                      ctypes.byref(fprog))
    if rc != 0:
        return {"ok": False, "error": f"seccomp(SET_MODE_FILTER): {_errno_text()}"}
    denied = sorted(SYSCALLS[arch]) + ["clone without CLONE_THREAD", "open/openat for writing"] \
        + [f"{name} to another process" for name in sorted(SELF_SIGNAL_SYSCALLS[arch])]
    return {"ok": True, "arch": arch, "instructions": len(code) // 8, "denied": denied}


def kernel_summary(report: dict) -> str:
    """One line per layer, for logs and the CLI."""
    lines = []
    for layer in ("rlimits", "netns", "privileges", "no_new_privs", "landlock", "seccomp"):
        entry = report.get(layer, {})
        if entry.get("ok"):
            extra = entry.get("mode") or (f"ABI {entry['abi']}" if "abi" in entry else "")
            lines.append(f"{layer}: on" + (f" ({extra})" if extra else ""))
        else:
            lines.append(f"{layer}: OFF ({entry.get('error', 'not tried')})")
    return "\n".join(lines)

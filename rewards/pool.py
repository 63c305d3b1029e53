"""A warm pool of sandbox worker processes, and the parent side of the worker protocol.

Each worker is a fresh interpreter started with ``subprocess`` (never a fork of this process,
which may hold torch, CUDA or threads): ``python -I -c <boot>``, an environment holding only
thread-count settings and no visible GPU, and an empty temporary working directory that is
removed when the worker ends (the worker then locks itself down: ``rewards.isolation``). A worker boots (imports torch, warms up the tracer, locks itself down) in the
background while the pool hands out the ones already ready, so validation in steady state
costs only the probing and tracing of the program itself.

The parent enforces the wall clock: a request that does not answer within ``wall_seconds`` gets
its worker killed (SIGKILL) and is rejected with reason ``resource``. A worker that dies (its
CPU budget ran out: SIGXCPU/SIGKILL from RLIMIT_CPU; a crash) is replaced. Workers are retired
after ``max_uses`` programs, so no program could leave state behind for long (the static gate
already rules out assignments to anything but local variables). A worker whose allocation
failed under its address-space limit answers normally and stays in service: the failed
allocation leaves nothing behind.

    pool = WorkerPool(SandboxConfig(pool_size=1))
    answer = pool.validate(source, num_keypoints=15, horizon=16)   # or raises ProgramRejected
    pool.close()
"""

from __future__ import annotations

import atexit
import json
import logging
import os
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

from rewards.errors import ProgramRejected
from rewards.graph import GraphLimits
from rewards.isolation import IsolationLimits
from rewards.probe import ProbeConfig
from rewards.static_check import StaticLimits

logger = logging.getLogger(__name__)

BOOT = ("import sys; sys.path.insert(0, sys.argv[1]); from rewards.worker import main; "
        "sys.exit(main(sys.argv[2:]))")
WORKER_ENV = {
    "CUDA_VISIBLE_DEVICES": "",  # the worker computes on the CPU: no program touches a GPU
    "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
    "PYTHONDONTWRITEBYTECODE": "1", "PYTHONHASHSEED": "0", "LC_ALL": "C",
}
MAX_ANSWER_BYTES = 32 * 1024 * 1024


@dataclass
class SandboxConfig:
    """Settings of the sandbox (``--set sandbox.<name>=...`` where a command exposes them).

    pool_size: warm idle workers kept ready.
    max_uses: programs a worker validates before it is retired.
    wall_seconds: per-program wall-clock budget.
    cpu_seconds: per-program CPU-time budget.
    start_seconds: how long a worker may take to boot (torch import + warm-up).
    workdir_parent: folder for the workers' empty working directories (default: the system
    temporary folder).
    deployment_batch: the particle batch B rewards are called with (the steering batch size;
    Table 2: 20); the parent replays every accepted stage at it before accepting.
    max_reward_ms: the longest one reward+gradient call at deployment_batch may take in the
    parent, in CPU time (not wall time, so a busy machine does not change a verdict); a slower
    stage is a resource rejection.
    """

    pool_size: int = 1
    max_uses: int = 32
    wall_seconds: float = 30.0
    cpu_seconds: float = 10.0
    start_seconds: float = 180.0
    workdir_parent: str | None = None
    deployment_batch: int = 20
    max_reward_ms: float = 100.0
    isolation: IsolationLimits = field(default_factory=IsolationLimits)
    probe: ProbeConfig = field(default_factory=ProbeConfig)
    static: StaticLimits = field(default_factory=StaticLimits)
    graph: GraphLimits = field(default_factory=GraphLimits)

    def __post_init__(self):
        if self.pool_size < 0:
            raise ValueError(f"pool_size must be >= 0, got {self.pool_size}")
        if self.max_uses < 1:
            raise ValueError(f"max_uses must be >= 1, got {self.max_uses}")
        if self.deployment_batch < 1:
            raise ValueError(f"deployment_batch must be >= 1, got {self.deployment_batch}")
        for name in ("wall_seconds", "cpu_seconds", "start_seconds", "max_reward_ms"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.cpu_seconds >= self.isolation.cpu_seconds_lifetime:
            raise ValueError("cpu_seconds must be below isolation.cpu_seconds_lifetime")

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> SandboxConfig:
        data = json.loads(text)
        nested = {f.name: f.default_factory for f in fields(cls)
                  if f.default_factory is not MISSING}
        return cls(**{k: nested[k](**v) if k in nested else v for k, v in data.items()})


class WorkerStartError(RuntimeError):
    """A worker could not boot (the pool retries once with a fresh one, then raises this)."""


class WorkerFailed(Exception):
    """A worker died, hung or broke the protocol (the pool turns this into a rejection)."""

    def __init__(self, rejection: ProgramRejected):
        super().__init__(rejection.message)
        self.rejection = rejection


def _package_root() -> str:
    return str(Path(__file__).resolve().parent.parent)


class Worker:
    """One sandbox worker process and its pipes."""

    def __init__(self, config: SandboxConfig):
        self.config = config
        self.tmpdir = tempfile.mkdtemp(prefix="vls-sandbox-", dir=config.workdir_parent)
        self.dirty = False
        self.started = time.perf_counter()
        self.proc = subprocess.Popen(
            [sys.executable, "-I", "-c", BOOT, _package_root(), config.to_json()],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            cwd=self.tmpdir, env=dict(WORKER_ENV), close_fds=True, start_new_session=True,
        )
        self.uses = 0
        self.ready: dict | None = None
        self._buffer = b""
        self._stderr_tail = b""
        self._killed_by_us = False
        self._drain = threading.Thread(target=self._drain_stderr, daemon=True)
        self._drain.start()
        self._next_id = 1

    def _drain_stderr(self) -> None:
        for chunk in iter(lambda: self.proc.stderr.read1(4096), b""):
            self._stderr_tail = (self._stderr_tail + chunk)[-4000:]

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.poll() is None

    def wait_ready(self) -> dict:
        """Block until the worker reports ready; return its ready message."""
        if self.ready is None:
            remaining = self.config.start_seconds - (time.perf_counter() - self.started)
            message = self._read_line(max(remaining, 0.1), during="starting")
            if not message.get("ready"):
                self.kill()
                raise WorkerStartError(f"sandbox worker failed its warm-up: {message.get('error')}; "
                                   f"stderr: {self.stderr_tail()}")
            self.ready = message
            logger.debug("sandbox worker %d ready after %.2f s", self.pid,
                         time.perf_counter() - self.started)
        return self.ready

    def request(self, source: str, num_keypoints: int, horizon: int) -> dict:
        self.wait_ready()
        self.uses += 1
        req = {"id": self._next_id, "source": source, "num_keypoints": num_keypoints,
               "horizon": horizon, "cpu_seconds": self.config.cpu_seconds}
        self._next_id += 1
        try:
            self.proc.stdin.write((json.dumps(req) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise WorkerFailed(self._death_rejection("receiving the program")) from None
        answer = self._read_line(self.config.wall_seconds, during="validating")
        if answer.get("id") != req["id"]:
            self.kill()
            raise WorkerFailed(ProgramRejected("runtime", "sandbox worker answered out of turn"))
        return answer

    def _read_line(self, timeout: float, during: str) -> dict:
        deadline = time.monotonic() + timeout
        fd = self.proc.stdout.fileno()
        with selectors.DefaultSelector() as sel:
            sel.register(fd, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    self.kill()
                    if during == "starting":
                        raise WorkerStartError(f"sandbox worker did not start within "
                                           f"{self.config.start_seconds:.0f} s; raise "
                                           "sandbox.start_seconds on a slow machine")
                    raise WorkerFailed(ProgramRejected(
                        "resource", f"the program took longer than the wall-clock limit of "
                        f"{self.config.wall_seconds:g} s while {during} and was stopped (an "
                        "endless or huge loop?)."))
                if not sel.select(remaining):
                    continue
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    if during == "starting":
                        self.proc.wait(timeout=5)
                        raise WorkerStartError(f"sandbox worker exited during start-up (code "
                                           f"{self.proc.returncode}): {self.stderr_tail()}")
                    raise WorkerFailed(self._death_rejection(during))
                self._buffer += chunk
                if len(self._buffer) > MAX_ANSWER_BYTES:
                    self.kill()
                    raise WorkerFailed(ProgramRejected(
                        "resource", f"the sandbox answer exceeded {MAX_ANSWER_BYTES} bytes"))
        line, self._buffer = self._buffer.split(b"\n", 1)
        try:
            return json.loads(line)
        except ValueError:
            self.kill()
            raise WorkerFailed(ProgramRejected("runtime", "sandbox worker sent malformed data")) \
                from None

    def _death_rejection(self, during: str) -> ProgramRejected:
        try:
            code = self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.kill()
            code = self.proc.returncode
        if code == -signal.SIGXCPU:
            return ProgramRejected("resource", f"the program exceeded its CPU-time budget of "
                                   f"{self.config.cpu_seconds:g} s while {during} and was "
                                   "stopped (an endless or huge loop or computation?).")
        if code == -signal.SIGKILL and not self._killed_by_us:
            return ProgramRejected("resource", f"the sandbox worker was killed (SIGKILL) while "
                                   f"{during}: the CPU-time hard limit, the kernel's "
                                   "out-of-memory killer or an outside kill.")
        if code == -signal.SIGSYS:
            return ProgramRejected("forbidden", "the program made a system call the sandbox "
                                   "forbids and was stopped.")
        tail = self.stderr_tail()
        return ProgramRejected("runtime", f"the sandbox worker died while {during} (exit code "
                               f"{code}){': ' + tail[-300:] if tail else ''}")

    def stderr_tail(self) -> str:
        return self._stderr_tail.decode(errors="replace").strip()

    def kill(self) -> None:
        if self.proc.poll() is None:
            self._killed_by_us = True
            self.proc.kill()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            logger.error("sandbox worker %d did not exit after SIGKILL", self.pid)
        self.close_pipes()

    def close(self) -> None:
        """Ask the worker to exit (stdin EOF), then make sure it did."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.close()
                self.proc.wait(timeout=2)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()

    def close_pipes(self) -> None:
        for pipe in (self.proc.stdin, self.proc.stdout):
            try:
                pipe.close()
            except OSError:
                pass
        if os.path.isdir(self.tmpdir):
            if os.listdir(self.tmpdir):
                self.dirty = True
                logger.error("sandbox worker %d left files in its working directory %s: %s",
                             self.pid, self.tmpdir, sorted(os.listdir(self.tmpdir))[:5])
            shutil.rmtree(self.tmpdir, ignore_errors=True)


class WorkerPool:
    """Keeps ``config.pool_size`` workers started and ready; validates programs on them."""

    def __init__(self, config: SandboxConfig | None = None):
        self.config = config or SandboxConfig()
        self._lock = threading.Lock()
        self._idle: list[Worker] = []
        self._closed = False
        self.isolation_report: dict | None = None
        self.stats = {"validated": 0, "cold_starts": 0, "workers_started": 0,
                      "dirty_workdirs": 0}
        self._fill()

    def _start(self) -> Worker:
        self.stats["workers_started"] += 1
        return Worker(self.config)

    def _end(self, worker: Worker, kill: bool = False) -> None:
        worker.kill() if kill else worker.close()
        self.stats["dirty_workdirs"] += int(worker.dirty)

    def _fill(self) -> None:
        with self._lock:
            while not self._closed and len(self._idle) < self.config.pool_size:
                self._idle.append(self._start())

    def _acquire(self) -> Worker:
        stale = []
        with self._lock:
            if self._closed:
                raise RuntimeError("the sandbox worker pool is closed")
            worker = None
            while self._idle:
                candidate = self._idle.pop(0)
                if candidate.alive():
                    worker = candidate
                    break
                stale.append(candidate)
        for dead in stale:
            self._end(dead, kill=True)
        if worker is None:
            self.stats["cold_starts"] += 1
            worker = self._start()
        return worker

    def _release(self, worker: Worker, retire: bool) -> None:
        with self._lock:
            keep = (not retire and not self._closed and worker.alive()
                    and worker.uses < self.config.max_uses
                    and len(self._idle) < max(self.config.pool_size, 1))
            if keep:
                self._idle.insert(0, worker)
        if not keep:
            self._end(worker)
        self._fill()  # a retired worker's replacement boots in the background

    def _discard(self, worker: Worker) -> None:
        self._end(worker, kill=True)
        self._fill()

    def _ready_worker(self) -> Worker:
        """A booted worker; one that dies while booting is replaced once by a fresh one."""
        for attempt in range(2):
            worker = self._acquire()
            try:
                worker.wait_ready()
                return worker
            except WorkerStartError:
                self._end(worker, kill=True)
                if attempt == 1:
                    raise
                logger.warning("sandbox worker %d failed to start; trying a fresh one", worker.pid)
            except BaseException:
                self._discard(worker)
                raise
        raise AssertionError("unreachable")

    def warm_up(self) -> dict:
        """Wait until a worker is ready; return its ready message (with the isolation report)."""
        worker = self._ready_worker()
        ready = worker.ready
        self.isolation_report = ready["isolation"]
        self._release(worker, retire=False)
        return ready

    def validate(self, source: str, num_keypoints: int, horizon: int) -> dict:
        """Run the worker-side checks; return the worker's answer or raise ProgramRejected."""
        worker = self._ready_worker()
        self.stats["validated"] += 1
        try:
            answer = worker.request(source, num_keypoints, horizon)
        except WorkerFailed as failed:
            self._discard(worker)
            raise failed.rejection from None
        except BaseException:
            self._discard(worker)
            raise
        self.isolation_report = worker.ready["isolation"]
        if not answer.get("ok"):
            rejection = ProgramRejected.from_dict(answer["rejection"])
            self._release(worker, retire=False)
            raise rejection
        self._release(worker, retire=False)
        return answer

    def close(self) -> None:
        """End every idle worker (a worker busy in another thread ends when it is released)."""
        with self._lock:
            self._closed = True
            idle, self._idle = self._idle, []
        for worker in idle:
            self._end(worker)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_DEFAULT: WorkerPool | None = None
_DEFAULT_PID: int | None = None
_DEFAULT_LOCK = threading.Lock()


def default_pool() -> WorkerPool:
    """The process-wide pool compile_program uses when none is given (closed at exit).

    A forked child never reuses its parent's pool (the worker pipes belong to the parent):
    it starts its own.
    """
    global _DEFAULT, _DEFAULT_PID
    with _DEFAULT_LOCK:
        if _DEFAULT is None or _DEFAULT._closed or _DEFAULT_PID != os.getpid():
            _DEFAULT = WorkerPool()
            _DEFAULT_PID = os.getpid()
            atexit.register(_DEFAULT.close)
        return _DEFAULT

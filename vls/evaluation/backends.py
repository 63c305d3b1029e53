"""Where episode jobs run: a local process pool (default) or a Ray cluster.

Both take the same ``(job, episode_dir, marker)`` items and call ``on_result(job, record)`` in the
parent as each episode finishes (in completion order), so results are stored as they come and an
interrupted sweep loses at most the episodes in flight. Each episode is seeded by its job alone,
so the backend never changes a result, only the wall time.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vls.evaluation.episode import EpisodeFn, error_record, execute_job, worker_init
from vls.evaluation.jobs import EpisodeJob

logger = logging.getLogger(__name__)

Item = tuple[EpisodeJob, "str | None", "str | None"]  # job, episode_dir, marker path
OnResult = Callable[[EpisodeJob, dict[str, Any]], None]
MAX_WORKER_DEATHS = 2  # an episode whose worker dies this often is recorded as crashed


def require_ray():
    """Import Ray or explain how to get it."""
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError(
            "the ray backend needs Ray: pip install 'vls[ray]' (or pip install ray), "
            "or use --backend local"
        ) from exc
    return ray


@dataclass
class LocalBackend:
    """A pool of ``workers`` spawned processes; ``workers=0`` runs the episodes in this process."""

    workers: int = 1

    def __post_init__(self) -> None:
        if self.workers < 0:
            raise ValueError(f"workers must be >= 0 (0 = in this process), got {self.workers}")

    def run(self, fn: EpisodeFn, items: list[Item], on_result: OnResult) -> None:
        if self.workers == 0:
            for job, episode_dir, marker in items:
                on_result(job, execute_job(fn, job, episode_dir, marker))
            return
        deaths: dict[str, int] = {}
        pending = list(items)
        while pending:
            pending = self._run_pool(fn, pending, on_result, deaths)

    def _run_pool(self, fn: EpisodeFn, items: list[Item], on_result: OnResult,
                  deaths: dict[str, int]) -> list[Item]:
        """Run ``items`` on a fresh pool; returns the items to retry when a worker died."""
        ctx = multiprocessing.get_context("spawn")  # never fork a process that has torch threads
        pool = ProcessPoolExecutor(max_workers=min(self.workers, len(items)), mp_context=ctx,
                                   initializer=worker_init)
        leftover: list[Item] = []
        try:
            futures = {pool.submit(execute_job, fn, *item): item for item in items}
            for fut in as_completed(futures):
                item = futures[fut]
                try:
                    rec = fut.result()
                except BrokenProcessPool:
                    leftover.append(item)
                    continue
                on_result(item[0], rec)
        except BaseException:  # Ctrl-C: do not wait for the episodes in flight
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
        retry = []
        for job, episode_dir, marker in leftover:
            if marker and Path(marker).exists():  # it was running when its worker died
                Path(marker).unlink(missing_ok=True)
                deaths[job.key] = deaths.get(job.key, 0) + 1
                if deaths[job.key] >= MAX_WORKER_DEATHS:
                    logger.warning("episode %s killed its worker %d times; recorded as crashed",
                                   job.key, deaths[job.key])
                    on_result(job, error_record(
                        job.seed, f"worker process died while running this episode ({deaths[job.key]} times)"))
                    continue
            retry.append((job, episode_dir, marker))
        if retry:
            logger.warning("a worker process died; restarting the pool for %d episode(s)", len(retry))
        return retry


def _ray_execute(fn: EpisodeFn, job: EpisodeJob, episode_dir: str | None) -> dict[str, Any]:
    worker_init()
    return execute_job(fn, job, episode_dir, None)


@dataclass
class RayBackend:
    """Ray tasks, one CPU each: ``address`` of a running cluster, or a local one of ``workers`` CPUs.

    For a remote cluster, vls (and the episode function's module) must be installed on its nodes.
    """

    workers: int = 2
    address: str | None = None

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise ValueError(f"the ray backend needs workers >= 1, got {self.workers}")

    def run(self, fn: EpisodeFn, items: list[Item], on_result: OnResult) -> None:
        ray = require_ray()
        started_here = not ray.is_initialized()
        if started_here:
            env = {"OMP_NUM_THREADS": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
            if self.address:
                check_reachable(self.address)
                ray.init(address=self.address, runtime_env={"env_vars": env}, log_to_driver=False)
            else:
                # a local cluster gets this interpreter's import path, so functions defined
                # outside the installed packages (tests, scripts) load in the workers too
                env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                         runtime_env={"env_vars": env})
        try:
            remote = ray.remote(num_cpus=1, max_retries=MAX_WORKER_DEATHS - 1)(_ray_execute)
            refs = {remote.remote(fn, job, episode_dir): job for job, episode_dir, _ in items}
            while refs:
                done, _ = ray.wait(list(refs), num_returns=1)
                job = refs.pop(done[0])
                try:
                    rec = ray.get(done[0])
                except ray.exceptions.RayError as exc:  # worker died or the task could not run
                    rec = error_record(job.seed, f"ray task failed: {type(exc).__name__}: {exc}")
                on_result(job, rec)
        finally:
            if started_here:
                ray.shutdown()


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast, with the address in the message, when a ``host:port`` or ``ray://host:port``
    cluster address does not accept a TCP connection (``ray.init`` would wait for minutes)."""
    import socket

    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        return  # "auto" and other forms Ray resolves itself
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise ConnectionError(f"cannot reach the Ray cluster at {address} ({exc}); start one with "
                              f"`ray start --head` or check --address") from None


def make_backend(name: str, workers: int | None = None, address: str | None = None):
    """``"local"`` or ``"ray"``; ``workers`` defaults to the number of CPU cores."""
    workers = (os.cpu_count() or 1) if workers is None else workers
    if name == "local":
        if address:
            raise ValueError("--address only applies to --backend ray")
        return LocalBackend(workers)
    if name == "ray":
        return RayBackend(max(workers, 1), address)
    raise ValueError(f"unknown backend {name!r}; choose from ['local', 'ray']")

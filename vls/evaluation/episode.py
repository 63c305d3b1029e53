"""The episode-function contract of a sweep, and the wrapper that makes a crash a result.

An episode function takes ``(job: EpisodeJob, episode_dir: Path | None)`` and returns the
episode's summary record, the same dict ``vls run`` writes per episode in ``summary.json``::

    {"seed", "success", "steps", "vlm_queries", "stages", "outcome", "chunk_ms_median", "error"}

It must be importable by name (a module-level function) so process pools and Ray workers can
load it. The default is ``vls.evaluation.run_job.run_episode_job``; tests plug in cheap fakes.
"""

from __future__ import annotations

import logging
import os
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vls.evaluation.jobs import EpisodeJob
from vls.runner import SUMMARY_KEYS as EPISODE_KEYS
from vls.runner import error_record

logger = logging.getLogger(__name__)

EpisodeFn = Callable[[EpisodeJob, "Path | None"], dict]
def normalize_record(job: EpisodeJob, rec: Any) -> dict[str, Any]:
    """Check an episode function's return value; a malformed one becomes an error record."""
    if not isinstance(rec, dict):
        return error_record(job.seed, f"episode function returned {type(rec).__name__}, not a dict")
    missing = [k for k in EPISODE_KEYS if k not in rec]
    if missing:
        return error_record(job.seed, f"episode function's record lacks {missing}")
    out = dict(rec)
    out["success"] = bool(out["success"])
    out["steps"] = int(out["steps"])
    return out


def execute_job(fn: EpisodeFn, job: EpisodeJob, episode_dir: str | None = None,
                marker: str | None = None) -> dict[str, Any]:
    """Run one job; exceptions become an error record, so a sweep never stops on one episode.

    ``marker`` (a file path) is written before the episode starts and removed after, so a sweep
    can tell which job was running when a worker process died.
    """
    if marker:
        Path(marker).parent.mkdir(parents=True, exist_ok=True)
        Path(marker).write_text(str(os.getpid()))
    t0 = time.perf_counter()
    try:
        rec = normalize_record(job, fn(job, Path(episode_dir) if episode_dir else None))
    except Exception as exc:  # noqa: BLE001 - a crashed episode is data, the sweep goes on
        logger.warning("episode %s crashed: %s: %s", job.key, type(exc).__name__, exc)
        rec = error_record(job.seed, f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=20))
    rec["wall_s"] = time.perf_counter() - t0
    if marker:
        Path(marker).unlink(missing_ok=True)
    return rec


def worker_init() -> None:
    """Process-pool / Ray worker set-up: one torch thread per worker, headless rendering."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:  # pragma: no cover - torch is a hard dependency
        pass

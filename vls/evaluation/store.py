"""Completed episodes of a sweep, one JSON file each, so an interrupted sweep resumes.

Layout under the sweep's output folder::

    episodes/<cell_id>/<NNNN>.json     {"job": {...}, "fingerprint": "...", "result": {...}}
    .running/<cell_id>__<NNNN>          present only while a worker runs that episode
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path
from typing import Any

from vls.evaluation.jobs import EpisodeJob

logger = logging.getLogger(__name__)


def write_json_atomic(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    tmp.write_text(json.dumps(data, indent=2, default=str, allow_nan=True))
    os.replace(tmp, path)


class ResultStore:
    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def result_path(self, job: EpisodeJob) -> Path:
        return self.root / "episodes" / job.cell_id / f"{job.episode:04d}.json"

    def marker_path(self, job: EpisodeJob) -> Path:
        return self.root / ".running" / f"{job.cell_id}__{job.episode:04d}"

    def episode_dir(self, job: EpisodeJob) -> Path:
        return self.root / "cells" / job.cell_id / "episodes" / f"{job.episode:04d}"

    def get(self, job: EpisodeJob, fingerprint: str | None = None) -> dict[str, Any] | None:
        """The stored result of ``job``, or None when absent, unreadable, from another job spec,
        or (when ``fingerprint`` is given) made under another resolved config or policy."""
        path = self.result_path(job)
        if not path.exists():
            return None
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            logger.warning("ignoring unreadable result %s (%s); the episode runs again", path, exc)
            return None
        if data.get("job") != job.to_dict():
            logger.info("stored result %s was made with other settings; the episode runs again", path)
            return None
        if fingerprint is not None and data.get("fingerprint") != fingerprint:
            logger.info("stored result %s was made with another preset or policy; the episode runs again", path)
            return None
        return data.get("result")

    def put(self, job: EpisodeJob, result: dict[str, Any], fingerprint: str | None = None) -> None:
        write_json_atomic(self.result_path(job), {"job": job.to_dict(), "fingerprint": fingerprint,
                                                  "result": result})

    def was_running(self, job: EpisodeJob) -> bool:
        return self.marker_path(job).exists()

    def clear_marker(self, job: EpisodeJob) -> None:
        self.marker_path(job).unlink(missing_ok=True)

"""``vls eval``'s episode function: one job of a suite as one ``vls run`` episode.

``run_episode_job(job, episode_dir)`` builds the job's run config (``job_config``), runs the
runner's episode and returns its summary record; ``job_fingerprint(job)`` names what a stored
result depends on beyond the job (the resolved config and the policy weights), so a sweep never
mixes episodes of an edited preset or a retrained policy in one cell.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
from pathlib import Path
from typing import Any

from vls.config import from_dict, to_dict
from vls.evaluation.jobs import EpisodeJob
from vls.run_config import RunConfig, build_run_config
from vls.runner import SUMMARY_KEYS, parts_for, run_episode, save_episode


def job_config(job: EpisodeJob) -> RunConfig:
    """The run config of one ``vls eval`` job: defaults (the preset of the task's world) <- job
    overrides <- the job's cell."""
    data = to_dict(build_run_config(None, [f"task={json.dumps(job.task)}", *job.overrides]))
    data.update(task=job.task, instruction=job.instruction, perturbation=job.perturbation,
                method=job.method, policy=job.policy, seed=job.seed, episodes=1)
    return from_dict(RunConfig, data)


def job_fingerprint(job: EpisodeJob) -> str:
    """A 16-hex-digit digest of the resolved run config (preset files and overrides applied; the
    seed left out) and the policy weights."""
    from vls.policies.checkpoint import WEIGHTS_FILE, resolve_checkpoint

    cfg = job_config(job)
    data = to_dict(cfg)
    data.pop("seed")
    digest = hashlib.sha1(json.dumps(data, sort_keys=True, default=str).encode())
    weights = resolve_checkpoint(cfg.checkpoint) / WEIGHTS_FILE
    stat = weights.stat()
    digest.update(_file_digest(str(weights), stat.st_size, stat.st_mtime_ns).encode())
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=64)
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    """SHA-1 of a file's bytes; ``size`` and ``mtime_ns`` only key the cache."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha1").hexdigest()


def run_episode_job(job: EpisodeJob, episode_dir: Path | None) -> dict[str, Any]:
    """Run the job's episode; write its files into ``episode_dir`` when given (else no video)."""
    cfg = job_config(job)
    if episode_dir is None:
        cfg = dataclasses.replace(cfg, video=dataclasses.replace(cfg.video, enabled=False))
    result = run_episode(cfg, job.seed, parts_for(cfg))
    if episode_dir is not None:
        save_episode(result, episode_dir, record=cfg.record)
    rec = result.record
    return {k: rec[k] for k in SUMMARY_KEYS} | {k: rec[k] for k in ("steered", "unsteered", "notes", "wait_share")}

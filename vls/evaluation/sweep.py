"""Run a suite: make the jobs, skip the ones already stored, run the rest, write the reports."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vls.config import save_config
from vls.evaluation.episode import EpisodeFn
from vls.evaluation.jobs import EpisodeJob, make_jobs
from vls.evaluation.provenance import COMMIT_FILE, code_commit
from vls.evaluation.report import aggregate, write_cell_summaries, write_results
from vls.evaluation.store import ResultStore
from vls.evaluation.suite import SuiteConfig

logger = logging.getLogger(__name__)


def default_episode_fn() -> EpisodeFn:
    from vls.evaluation.run_job import run_episode_job

    return run_episode_job


def default_fingerprint() -> Callable[[EpisodeJob], str]:
    from vls.evaluation.run_job import job_fingerprint

    return job_fingerprint


def run_suite(
    suite: SuiteConfig,
    out_dir: str | Path,
    backend: Any,
    *,
    episode_fn: EpisodeFn | None = None,
    fingerprint: Callable[[EpisodeJob], str] | None = None,
    retry_errors: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run every job of ``suite`` not yet stored under ``out_dir`` on ``backend``.

    Completed episodes are stored one JSON each as they finish, so calling this again after an
    interruption runs only what is missing (and, with ``retry_errors``, the crashed ones).
    ``fingerprint(job)`` names what a result depends on beyond the job itself (for the default
    episode function: the resolved run config and the policy weights, ``job_fingerprint``); a
    stored result with another fingerprint runs again, so an edited preset file or a retrained
    policy never mixes old and new episodes in one cell. Computed once per cell; the seed and
    episode index must not enter it.
    Returns ``{"rows", "results", "jobs", "ran", "reused", "wall_s"}``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    save_config(suite, out / "suite.yaml")
    (out / COMMIT_FILE).write_text(code_commit() + "\n")
    fn = episode_fn or default_episode_fn()
    if fingerprint is None and episode_fn is None:
        fingerprint = default_fingerprint()
    jobs = make_jobs(suite)
    store = ResultStore(out)
    cell_prints: dict[str, str | None] = {}

    def print_of(job: EpisodeJob) -> str | None:
        if job.cell_id not in cell_prints:
            cell_prints[job.cell_id] = fingerprint(job) if fingerprint else None
        return cell_prints[job.cell_id]

    results: dict[str, dict[str, Any]] = {}
    todo: list[EpisodeJob] = []
    for job in jobs:
        rec = store.get(job, print_of(job))
        if rec is not None and not (retry_errors and rec.get("error")):
            results[job.key] = rec
        else:
            todo.append(job)
            store.clear_marker(job)
    if results:
        logger.info("resuming: %d of %d episodes already done, %d to run", len(results), len(jobs), len(todo))
    items = [(j, str(store.episode_dir(j)) if j.save_outputs else None, str(store.marker_path(j)))
             for j in todo]

    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), desc="episodes", unit="ep", dynamic_ncols=True)
    wins = 0

    def on_result(job: EpisodeJob, rec: dict[str, Any]) -> None:
        nonlocal wins
        store.put(job, rec, print_of(job))
        results[job.key] = rec
        wins += bool(rec["success"])
        if bar is not None:
            bar.update(1)
            bar.set_postfix(success=f"{wins}/{bar.n}")

    t0 = time.perf_counter()
    try:
        if todo:
            backend.run(fn, items, on_result)
    finally:
        if bar is not None:
            bar.close()
        wall = time.perf_counter() - t0
        rows = aggregate(jobs, results)
        notes = [f"suite: {suite.name or 'unnamed'}; {suite.num_cells} cells × {suite.episodes} episodes, "
                 f"seeds {suite.seed}..{suite.seed + suite.episodes - 1}",
                 f"run-config overrides: {list(suite.overrides) or 'none'}"]
        if len(results) < len(jobs):
            notes.append(f"INCOMPLETE: {len(results)} of {len(jobs)} episodes done; run the same command again to resume")
        write_results(rows, out, title=f"VLS evaluation{': ' + suite.name if suite.name else ''}", notes=notes)
        write_cell_summaries(jobs, results, out)
    return {"rows": rows, "results": results, "jobs": jobs, "ran": len(todo), "reused": len(jobs) - len(todo),
            "wall_s": wall}

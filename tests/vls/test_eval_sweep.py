"""Evaluation sweeps with cheap fake episode functions: jobs, resume, crashes, backends, reports."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from vls.evaluation import (
    EpisodeJob,
    LocalBackend,
    SuiteConfig,
    SuiteTask,
    load_suite,
    make_backend,
    make_jobs,
    run_suite,
)
from vls.evaluation.report import aggregate, format_table

P_SUCCESS = {"base": 0.3, "vls": 0.9, "crashy": 0.5}


def fake_episode(job: EpisodeJob, episode_dir: Path | None) -> dict:
    """Deterministic in the job alone, like a real seeded episode."""
    rng = np.random.default_rng([job.seed, sum(map(ord, job.method + job.perturbation))])
    if job.method == "crashy" and job.seed % 3 == 0:
        raise RuntimeError(f"boom at seed {job.seed}")
    success = bool(rng.random() < P_SUCCESS[job.method])
    return {"seed": job.seed, "success": success, "steps": int(rng.integers(20, 100)),
            "vlm_queries": 1, "stages": [1], "outcome": {"touched": "red cube" if success else None},
            "chunk_ms_median": 10.0, "error": None}


def dying_episode(job: EpisodeJob, episode_dir: Path | None) -> dict:
    if job.seed == 1:
        os._exit(3)  # a native crash: the worker process vanishes
    return fake_episode(job, episode_dir)


class Interrupt(BaseException):
    """Stands in for Ctrl-C: not an Exception, so the sweep does not swallow it."""


def _suite(**kw) -> SuiteConfig:
    base = dict(tasks=[SuiteTask("touch_cube", ["touch the red cube"])], perturbations=["none", "position"],
                methods=["base", "vls"], episodes=5, seed=10)
    base.update(kw)
    return SuiteConfig(**base)


def _strip(results: dict) -> dict:
    return {k: {f: v for f, v in r.items() if f not in ("wall_s", "traceback")} for k, r in results.items()}


def test_jobs_share_seeds_across_methods():
    jobs = make_jobs(_suite())
    assert len(jobs) == 2 * 2 * 5
    by_cell: dict = {}
    for j in jobs:
        by_cell.setdefault(j.cell, []).append(j.seed)
    assert all(seeds == [10, 11, 12, 13, 14] for seeds in by_cell.values())
    assert len({j.key for j in jobs}) == len(jobs)


def test_suite_file_and_bad_suites(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("tasks:\n  - {task: touch_cube, instructions: [\"touch the red cube\"]}\n"
                    "perturbations: [none]\nmethods: [base]\nepisodes: 2\n")
    suite = load_suite(path, ["steering.num_steps=5"])
    assert suite.policies == ["diffusion"] and suite.overrides == ["steering.num_steps=5"]
    path.write_text("tasks: [{task: touch_cube}]\n")
    with pytest.raises(ValueError, match="needs instructions"):
        load_suite(path)
    path.write_text("tasks: [{task: touch_cube, instructions: [a]}]\nmethods: [vls, vls]\n")
    with pytest.raises(ValueError, match="more than once"):
        load_suite(path)
    path.write_text("tasks: [{task: touch_cube, instructions: [a]}]\nepisode: 3\n")
    with pytest.raises(ValueError, match="unknown option"):
        load_suite(path)
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("slurm")


def test_crash_is_recorded_and_sweep_goes_on(tmp_path):
    suite = _suite(methods=["crashy"], perturbations=["none"], episodes=6, seed=0)
    out = run_suite(suite, tmp_path, LocalBackend(0), episode_fn=fake_episode, progress=False)
    recs = [out["results"][j.key] for j in out["jobs"]]
    assert [r["error"] is not None for r in recs] == [s % 3 == 0 for s in range(6)]
    assert "boom at seed 3" in recs[3]["error"] and "RuntimeError" in recs[3]["traceback"]
    row = out["rows"][0]
    assert row["n"] == 6 and row["errors"] == 2
    assert row["success_rate"] == sum(r["success"] for r in recs) / 6


def test_interrupted_sweep_resumes_from_stored_episodes(tmp_path):
    suite = _suite()
    calls: list[str] = []

    def flaky(job, episode_dir):
        if len(calls) == 7:
            raise Interrupt
        calls.append(job.key)
        return fake_episode(job, episode_dir)

    with pytest.raises(Interrupt):
        run_suite(suite, tmp_path, LocalBackend(0), episode_fn=flaky, progress=False)
    assert len(list((tmp_path / "episodes").rglob("*.json"))) == 7
    assert "INCOMPLETE" in (tmp_path / "results.md").read_text()

    second: list[str] = []

    def counting(job, episode_dir):
        second.append(job.key)
        return fake_episode(job, episode_dir)

    out = run_suite(suite, tmp_path, LocalBackend(0), episode_fn=counting, progress=False)
    assert out["reused"] == 7 and len(second) == 13 and not set(second) & set(calls)
    fresh = run_suite(suite, tmp_path / "fresh", LocalBackend(0), episode_fn=fake_episode, progress=False)
    assert _strip(out["results"]) == _strip(fresh["results"])
    assert out["rows"] == fresh["rows"]
    # a changed suite setting invalidates the stored episodes it touches
    changed = run_suite(_suite(overrides=["steering.num_steps=3"]), tmp_path, LocalBackend(0),
                        episode_fn=fake_episode, progress=False)
    assert changed["ran"] == 20


def test_a_stored_episode_with_another_fingerprint_runs_again(tmp_path):
    """A preset file edited or a policy retrained between runs (the job spec itself unchanged)."""
    suite = _suite(perturbations=["none"])
    ran: list[str] = []

    def counting(job, episode_dir):
        ran.append(job.key)
        return fake_episode(job, episode_dir)

    def print_of(version):
        return lambda job: f"{version}:{job.method}"

    first = run_suite(suite, tmp_path, LocalBackend(0), episode_fn=counting, fingerprint=print_of("a"),
                      progress=False)
    assert first["ran"] == 10
    stored = json.loads(next((tmp_path / "episodes").rglob("0000.json")).read_text())
    assert stored["fingerprint"] in ("a:base", "a:vls")
    again = run_suite(suite, tmp_path, LocalBackend(0), episode_fn=counting, fingerprint=print_of("a"),
                      progress=False)
    assert again["ran"] == 0 and again["reused"] == 10
    edited = run_suite(suite, tmp_path, LocalBackend(0), episode_fn=counting, fingerprint=print_of("b"),
                       progress=False)
    assert edited["ran"] == 10 and len(ran) == 20


def test_process_pool_matches_in_process_and_survives_a_dead_worker(tmp_path):
    suite = _suite(perturbations=["none"], episodes=4)
    serial = run_suite(suite, tmp_path / "a", LocalBackend(0), episode_fn=fake_episode, progress=False)
    pooled = run_suite(suite, tmp_path / "b", LocalBackend(2), episode_fn=fake_episode, progress=False)
    assert _strip(serial["results"]) == _strip(pooled["results"])
    suite = _suite(perturbations=["none"], methods=["base"], episodes=3, seed=0)
    out = run_suite(suite, tmp_path / "c", LocalBackend(2), episode_fn=dying_episode, progress=False)
    recs = {j.seed: out["results"][j.key] for j in out["jobs"]}
    assert "worker process died" in recs[1]["error"]
    assert recs[0]["error"] is None and recs[2]["error"] is None


def test_reports_are_written(tmp_path):
    out = run_suite(_suite(), tmp_path, LocalBackend(0), episode_fn=fake_episode, progress=False)
    rows = json.loads((tmp_path / "results.json").read_text())
    assert rows == out["rows"] and len(rows) == 4
    assert set(rows[0]) >= {"task", "instruction", "perturbation", "method", "policy", "n", "success_rate",
                            "ci95", "mean_steps", "chunk_ms_median"}
    for r in rows:
        assert r["n"] == 5 and r["ci95"][0] <= r["success_rate"] <= r["ci95"][1]
    md = (tmp_path / "results.md").read_text()
    assert "| touch_cube | touch the red cube | position | vls |" in md and "INCOMPLETE" not in md
    assert (tmp_path / "results.png").read_bytes()[:4] == b"\x89PNG"
    cell = json.loads(next((tmp_path / "cells").glob("*/summary.json")).read_text())
    assert cell["n_episodes"] == 5 and len(cell["episodes"]) == 5


def test_aggregate_counts_only_finished_episodes():
    jobs = make_jobs(_suite(methods=["base"], perturbations=["none"], episodes=4))
    results = {jobs[0].key: fake_episode(jobs[0], None)}
    (row,) = aggregate(jobs, results)
    assert row["n"] == 1


@pytest.mark.slow  # starting Ray takes 5-30 s on a busy 2-core machine
def test_ray_and_local_agree(tmp_path):
    pytest.importorskip("ray")  # optional extra: pip install "vls[ray]"
    from vls.evaluation import RayBackend

    suite = _suite(episodes=3)
    local = run_suite(suite, tmp_path / "local", LocalBackend(2), episode_fn=fake_episode, progress=False)
    ray_out = run_suite(suite, tmp_path / "ray", RayBackend(2), episode_fn=fake_episode, progress=False)
    assert _strip(local["results"]) == _strip(ray_out["results"])
    assert local["rows"] == ray_out["rows"]


@pytest.mark.parametrize("path", sorted((Path(__file__).parents[2] / "configs" / "suites").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_bundled_suites_load_and_name_registered_methods(path):
    from sim import TASKS
    from vls.steering import METHODS

    suite = load_suite(path)
    assert set(suite.methods) <= set(METHODS), path.name
    assert {t.task for t in suite.tasks} <= set(TASKS), path.name


def test_aggregate_counts_episodes_that_ran_unsteered():
    jobs = make_jobs(_suite(methods=["base", "vls"], perturbations=["none"], episodes=3))
    results = {j.key: {**fake_episode(j, None), "unsteered": j.method == "vls" and j.episode == 1} for j in jobs}
    rows = {r["method"]: r for r in aggregate(jobs, results)}
    assert rows["vls"]["unsteered"] == 1 and rows["base"]["unsteered"] == 0
    assert format_table(list(rows.values())).splitlines()[0].endswith("| errors | unsteered |")


def test_an_unreachable_ray_address_fails_fast_with_the_address():
    import socket
    import time

    from vls.evaluation.backends import check_reachable

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.perf_counter()
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}"):
        check_reachable(f"127.0.0.1:{port}", timeout_s=2.0)
    assert time.perf_counter() - t0 < 3.0
    check_reachable("auto")  # left to Ray


def test_a_sweep_records_the_commit_its_results_were_measured_at(tmp_path):
    from vls.evaluation.provenance import code_commit, measured_commit

    run_suite(_suite(episodes=1), tmp_path, LocalBackend(1), episode_fn=fake_episode, progress=False)
    assert measured_commit(tmp_path) == code_commit()
    assert "did not record" in measured_commit(tmp_path / "elsewhere")

"""`vls eval` with real (tiny) episodes: the default episode function, the CLI, resume, backends."""

from __future__ import annotations

import json

import pytest

from vls.cli import main

TINY = ["steering.batch_size=2", "steering.num_steps=2", "steering.mcmc_steps=1", "max_steps=8"]


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory):
    import torch

    from vls.policies import PolicyConfig, make_policy, save_checkpoint

    torch.manual_seed(2)
    root = tmp_path_factory.mktemp("evalreal")
    ckpt = save_checkpoint(make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32,
                                                    time_embed_dim=16)), root / "ckpt", provenance={})
    path = root / "suite.yaml"
    path.write_text(
        "name: tiny\n"
        "tasks:\n  - {task: touch_cube, instructions: [\"touch the blue cube\"]}\n"
        "perturbations: [none]\nmethods: [base, best-of-n]\n"
        f"policies: [\"{ckpt}\"]\nepisodes: 2\nseed: 4\n"
        f"overrides: {json.dumps(TINY)}\n")
    return path


def test_eval_command_runs_real_episodes_and_resumes(suite_file, tmp_path, capsys):
    out = tmp_path / "eval"
    assert main(["eval", "--suite", str(suite_file), "--workers", "0", "--out", str(out)]) == 0
    rows = json.loads((out / "results.json").read_text())
    assert [r["method"] for r in rows] == ["base", "best-of-n"]
    assert all(r["n"] == 2 and r["errors"] == 0 and r["instruction"] == "touch the blue cube" for r in rows)
    stored = sorted((out / "episodes").rglob("*.json"))
    assert len(stored) == 4
    first = json.loads(stored[0].read_text())
    assert first["result"]["seed"] in (4, 5) and first["result"]["error"] is None
    assert "4 episode(s) run" in capsys.readouterr().out
    assert main(["eval", "--suite", str(suite_file), "--workers", "0", "--out", str(out)]) == 0
    again = capsys.readouterr().out
    assert "0 episode(s) run" in again and "4 reused" in again


def test_job_fingerprint_follows_the_resolved_config_and_the_weights(suite_file, tmp_path):
    import dataclasses
    import shutil

    from vls.evaluation import load_suite, make_jobs
    from vls.evaluation.run_job import job_fingerprint

    job, other_seed = make_jobs(load_suite(suite_file))[:2]
    assert other_seed.seed != job.seed
    assert job_fingerprint(other_seed) == job_fingerprint(job)
    retuned = dataclasses.replace(job, overrides=job.overrides + ("steering.clip_x0=1.7",))
    assert job_fingerprint(retuned) != job_fingerprint(job)
    copy = tmp_path / "ckpt"
    shutil.copytree(job.policy, copy)
    moved = dataclasses.replace(job, policy=str(copy))
    same_weights = job_fingerprint(moved)
    weights = copy / "model.safetensors"
    data = weights.read_bytes()
    weights.write_bytes(data[:-1] + bytes([data[-1] ^ 1]))
    assert job_fingerprint(moved) != same_weights


@pytest.mark.slow
def test_real_episodes_agree_on_local_pool_and_ray(suite_file, tmp_path):
    pytest.importorskip("ray")
    from vls.evaluation import LocalBackend, RayBackend, load_suite, run_suite

    suite = load_suite(suite_file)
    local = run_suite(suite, tmp_path / "local", LocalBackend(2), progress=False)
    ray_out = run_suite(suite, tmp_path / "ray", RayBackend(2), progress=False)

    def strip(res):
        return {k: {f: v for f, v in r.items() if f not in ("wall_s", "chunk_ms_median")} for k, r in res.items()}

    assert strip(local["results"]) == strip(ray_out["results"])
    assert [r["success_rate"] for r in local["rows"]] == [r["success_rate"] for r in ray_out["rows"]]

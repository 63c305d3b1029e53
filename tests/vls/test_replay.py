"""`vls replay` on recorded episodes: exact check, run folders, damaged recordings, Rerun export."""

from __future__ import annotations

import json
import shutil

import h5py
import pytest

from vls.cli import main


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """Two recorded base episodes of a tiny untrained policy (cheap; replay is what is tested)."""
    import torch

    from vls.policies import PolicyConfig, make_policy, save_checkpoint
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    torch.manual_seed(1)
    root = tmp_path_factory.mktemp("replay")
    ckpt = save_checkpoint(make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32,
                                                    time_embed_dim=16)), root / "ckpt", provenance={})
    cfg = build_run_config(None, [f"policy={ckpt}", "method=vls-no-fk", "steering.batch_size=2",
                                  "steering.num_steps=2", "steering.mcmc_steps=1", "max_steps=16",
                                  "episodes=2", "video.enabled=false"])
    run_episodes(cfg, root / "run", progress=False)
    return root / "run"


def test_replay_command_on_an_episode_and_a_run(run_dir, capsys):
    assert main(["replay", str(run_dir / "episodes" / "0000")]) == 0
    doc = json.loads((run_dir / "episodes" / "0000" / "replay.json").read_text())
    assert doc["identical"] is True and doc["max_abs_action_diff"] == 0.0 and doc["chunks"] >= 2
    assert main(["replay", str(run_dir)]) == 0
    agg = json.loads((run_dir / "replay_summary.json").read_text())
    assert agg["episodes"] == 2 and agg["identical"] == 2
    assert "2/2 episodes identical" in capsys.readouterr().out


def test_what_if_replay_with_another_method(run_dir, tmp_path):
    ep = run_dir / "episodes" / "0001"
    assert main(["replay", str(ep), "--set", "method=vls", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "replay.json").read_text())
    assert doc["mode"] == "what-if" and doc["overrides"] == ["method=vls"]
    assert {"chunks_changed", "mean_reward_change", "stage_changes"} <= set(doc["summary"])


def test_damaged_recordings_are_named(run_dir, tmp_path, capsys):
    ep = tmp_path / "ep"
    shutil.copytree(run_dir / "episodes" / "0000", ep)
    with h5py.File(ep / "recording.h5", "r+") as f:
        obs = f["chunks/00001/obs/qpos"]
        obs[0] = obs[0] + 0.5
    assert main(["replay", str(ep)]) == 2
    assert "/chunks/00001/obs/qpos" in capsys.readouterr().out
    data = (run_dir / "episodes" / "0000" / "recording.h5").read_bytes()
    (ep / "recording.h5").write_bytes(data[: len(data) // 3])
    assert main(["replay", str(ep)]) == 2
    assert "truncated" in capsys.readouterr().out
    assert main(["replay", str(tmp_path / "nothing")]) == 2


def test_rerun_export(run_dir, tmp_path):
    pytest.importorskip("rerun")  # optional extra: pip install "vls[rerun]"
    from vls.rerun_export import export_rerun

    out = export_rerun(run_dir / "episodes" / "0000", tmp_path / "ep.rrd")
    assert out.stat().st_size > 10_000
    assert out.read_bytes()[:3] == b"RRF"  # Rerun's file magic


def test_recordings_from_before_the_kinematics_option_replay_with_pytorch_kinematics(run_dir):
    from types import SimpleNamespace

    from vls.recording import read_recording
    from vls.replay import _config

    rec = read_recording(run_dir / "episodes" / "0000" / "recording.h5")
    assert rec.meta["config"]["kinematics"] == "batched"  # what a run uses now, recorded
    assert _config(rec, []).kinematics == "batched"
    legacy = {k: v for k, v in rec.meta["config"].items() if k != "kinematics"}
    assert _config(SimpleNamespace(meta={"config": legacy}, path=rec.path), []).kinematics == "pk"


def test_overlapped_execution_continues_each_chunk_and_replays_exactly(run_dir, tmp_path):
    """overlap_steps=2: every chunk after the first starts with the two actions the previous one
    executed while it was computed, executes from entry 2, and the episode replays exactly."""
    import numpy as np

    from vls.recording import read_recording
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    rec0 = read_recording(run_dir / "episodes" / "0000" / "recording.h5")
    cfg = build_run_config(None, [f"policy={rec0.meta['config']['policy']}", "method=vls-no-fk",
                                  "steering.batch_size=2", "steering.num_steps=2",
                                  "steering.mcmc_steps=1", "max_steps=24", "overlap_steps=2",
                                  "video.enabled=false"])
    summary = run_episodes(cfg, tmp_path / "run", progress=False)
    ep = tmp_path / "run" / "episodes" / "0000"
    rec = read_recording(ep / "recording.h5")
    chunks = [np.asarray(c["chunk"]) for c in rec.chunks]
    n = rec.meta["action_steps"]
    assert len(chunks) >= 3 and 0.0 <= summary["episodes"][0]["wait_share"] < 1.0
    for i in range(1, len(chunks)):
        start = 0 if i == 1 else 2
        np.testing.assert_allclose(chunks[i][:2], chunks[i - 1][start + n - 2:start + n], atol=1e-6)
    assert main(["replay", str(ep)]) == 0
    assert json.loads((ep / "replay.json").read_text())["identical"] is True


def test_the_recorded_robot_base_reaches_the_request_and_old_recordings_replay(run_dir, tmp_path, monkeypatch,
                                                                                caplog):
    """A run records the world's robot base and replay asks the VLM with it again (the same
    request hash, no fallback); a recording from before it was stored still replays exactly."""
    from sim.env import TabletopEnv
    from sim.world import RobotBase
    from vls.recording import read_recording, write_recording
    from vls.replay import replay_episode
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    def without_robot_base(src, dst):
        rec = read_recording(src / "recording.h5")
        data = {**rec.data, "meta": {k: v for k, v in rec.meta.items() if k != "robot_base"}}
        write_recording(dst / "recording.h5", data)
        return dst

    tabletop = run_dir / "episodes" / "0000"
    assert read_recording(tabletop / "recording.h5").meta["robot_base"] == {"position": [0.0, 0.0, 0.0], "yaw": 0.0}
    old = replay_episode(without_robot_base(tabletop, tmp_path / "old"))  # origin: the same prompt
    assert old["identical"] and old["program_identical"]

    elsewhere = RobotBase((-0.66, 0.0, 0.0), 0.0)
    monkeypatch.setattr(TabletopEnv, "robot_base", property(lambda self: elsewhere))
    rec0 = read_recording(tabletop / "recording.h5")
    cfg = build_run_config(None, [f"policy={rec0.meta['config']['policy']}", "method=vls-no-fk",
                                  "steering.batch_size=2", "steering.num_steps=2", "steering.mcmc_steps=1",
                                  "max_steps=8", "video.enabled=false"])
    run_episodes(cfg, tmp_path / "run", progress=False)
    ep = tmp_path / "run" / "episodes" / "0000"
    rec = read_recording(ep / "recording.h5")
    assert rec.meta["robot_base"] == {"position": [-0.66, 0.0, 0.0], "yaw": 0.0}
    assert "Robot: base at [-0.660, 0.000, 0.000]" in rec["vlm"][0]["prompt"]
    caplog.set_level("WARNING", logger="rewards.vlm.replay")
    assert replay_episode(ep)["identical"]
    assert "differs from every recorded one" not in caplog.text          # the recorded request again
    stripped = replay_episode(without_robot_base(ep, tmp_path / "stripped"))
    assert stripped["identical"] and "differs from every recorded one" in caplog.text  # the origin's prompt

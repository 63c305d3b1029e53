"""`vls run` from the command line on a tiny untrained checkpoint."""

from __future__ import annotations

import json

import pytest

from vls.cli import main


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    import torch

    from vls.policies import PolicyConfig, make_policy, save_checkpoint

    torch.manual_seed(3)
    policy = make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32, time_embed_dim=16))
    return save_checkpoint(policy, tmp_path_factory.mktemp("ckpt") / "tiny", provenance={})


def test_run_command_end_to_end(tiny_checkpoint, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "--task", "touch_cube", "--instruction", "touch the green cube", "--method", "vls",
                 "--episodes", "1", "--seed", "7", "--policy", str(tiny_checkpoint), "--max-steps", "8",
                 "--set", "steering.batch_size=2", "--set", "steering.num_steps=2",
                 "--set", "steering.mcmc_steps=1", "--set", "video.scale=1", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert str(out / "summary.json") in text
    summary = json.loads((out / "summary.json").read_text())
    episode = summary["episodes"][0]
    assert f"success {int(episode['success'])}/1" in text  # the table says what the summary holds
    assert summary["config"]["instruction"] == "touch the green cube" and summary["config"]["seed"] == 7
    assert episode["targets"] == {"cube": "green cube"} and episode["steered"] and episode["error"] is None
    # the episode ends at the step limit or at the first touch, and only a green touch succeeds
    touched = episode["outcome"]["touched"]
    assert episode["steps"] == 8 or touched is not None
    assert episode["success"] == (touched == "green cube")
    assert (out / "episodes" / "0000" / "video.mp4").stat().st_size > 1000
    assert "instruction: touch the green cube" in (out / "config.yaml").read_text()


def test_run_command_rejects_bad_options(capsys):
    assert main(["run", "--method", "vls-turbo", "--out", "unused"]) == 2
    assert "unknown method 'vls-turbo'" in capsys.readouterr().err
    assert main(["run", "--instruction", "touch the moon", "--out", "unused"]) == 2
    assert "names no object" in capsys.readouterr().err

"""Training: the loss falls on a small demo file, resuming equals an uninterrupted run, the CLI."""

import numpy as np
import pytest
import torch

from vls.cli import main
from vls.config import build_config
from vls.policies import load_policy
from vls.policies.dataset import load_windows
from vls.policies.synthetic import write_synthetic_demos
from vls.policies.training import STATE_FILE, TrainRunConfig, train_policy

TINY = [
    "policy.down_dims=[16, 32]", "policy.obs_hidden=32", "policy.cond_dim=32",
    "policy.token_dim=16", "policy.time_embed_dim=16", "policy.num_train_steps=20", "policy.num_inference_steps=4",
    "train.batch_size=32", "train.warmup_steps=20", "train.log_every=10", "train.lr=3e-3",
]


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    return write_synthetic_demos(tmp_path_factory.mktemp("demos") / "demos.hdf5", num_demos=12, seed=0)


def tiny_cfg(kind, steps, extra=()):
    return build_config(TrainRunConfig, overrides=[f"policy.kind={kind}", f"train.steps={steps}",
                                                   *TINY, *extra])


def test_windows_pad_with_the_last_action(demos):
    cfg = tiny_cfg("diffusion", 1).policy
    w = load_windows(demos, cfg)
    assert w.actions.shape[1:] == (16, 8) and w.obs["objects"].shape[1:] == (6, 4)
    last = w.actions[w.demo_index == 0][-1]
    assert torch.equal(last, last[:1].expand_as(last))


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_tiny_model_loss_falls(kind, demos, tmp_path):
    steps = []

    result = train_policy(tiny_cfg(kind, 200), demos, tmp_path / kind, seed=0,
                          progress=lambda s, loss: steps.append(loss))
    assert len(steps) == 200
    first, last = sum(steps[:20]) / 20, sum(steps[-20:]) / 20
    assert last < 0.6 * first, f"loss did not fall enough: {first:.3f} -> {last:.3f}"
    assert (tmp_path / kind / "training_curve.png").stat().st_size > 1000
    prov = (tmp_path / kind / "provenance.json").read_text()
    assert '"data_sha256"' in prov and '"training_steps": 200' in prov and '"cpu_time_s"' in prov
    policy = load_policy(tmp_path / kind)
    assert policy.kind == kind and result.steps == 200
    assert result.cpu_time_s > 0 and result.wall_time_s > 0


def test_resume_matches_an_uninterrupted_run(demos, tmp_path):
    extra = ["train.save_every=15"]
    full = train_policy(tiny_cfg("flow", 30, extra), demos, tmp_path / "full", seed=3)
    train_policy(tiny_cfg("flow", 15, extra), demos, tmp_path / "parts", seed=3)
    resumed = train_policy(tiny_cfg("flow", 30, extra), demos, tmp_path / "parts", seed=3)
    assert resumed.resumed_from == 15 and full.steps == resumed.steps == 30
    a, b = load_policy(tmp_path / "full").state_dict(), load_policy(tmp_path / "parts").state_dict()
    for k in a:
        assert torch.equal(a[k], b[k]), k
    state = torch.load(tmp_path / "parts" / STATE_FILE, weights_only=True)
    assert int(state["step"]) == 30


def test_resume_refuses_another_config(demos, tmp_path):
    train_policy(tiny_cfg("flow", 5), demos, tmp_path / "run", seed=0)
    with pytest.raises(ValueError, match="another config or data"):
        train_policy(tiny_cfg("flow", 10, ["train.lr=1e-4"]), demos, tmp_path / "run", seed=0)


def test_cli_trains_and_writes_the_checkpoint(demos, tmp_path, capsys):
    out = tmp_path / "cli"
    sets = [a for s in TINY for a in ("--set", s)]
    rc = main(["train", "--policy", "diffusion", "--data", str(demos), "--out", str(out),
               "--steps", "12", "--seed", "1", *sets])
    assert rc == 0
    assert "final loss" in capsys.readouterr().out
    for name in ("config.json", "model.safetensors", "provenance.json", "train_config.yaml",
                 "training_curve.png", STATE_FILE):
        assert (out / name).exists(), name
    assert load_policy(out).cfg.down_dims == [16, 32]


def test_cli_reports_bad_input(demos, tmp_path, capsys):
    rc = main(["train", "--policy", "flow", "--data", str(tmp_path / "missing.hdf5"),
               "--out", str(tmp_path / "x")])
    assert rc == 2 and "does not exist" in capsys.readouterr().err
    rc = main(["train", "--policy", "flow", "--data", str(demos), "--out", str(tmp_path / "y"),
               "--set", "policy.kind=diffusion"])
    assert rc == 2 and "conflicts" in capsys.readouterr().err
    rc = main(["train", "--policy", "flow", "--data", str(demos), "--out", str(tmp_path / "z"),
               "--set", "policy.max_objects=8", "--steps", "1"])
    assert rc == 2 and "obs/objects has shape" in capsys.readouterr().err


def test_proprio_noise_keeps_the_observation_consistent():
    from sim import robot
    from vls.policies.adapters import JointToEETrajectory
    from vls.policies.training import ProprioNoise

    home = torch.tensor(np.array(robot.HOME_QPOS), dtype=torch.float32).repeat(64, 1)
    obs = {"qpos": home, "ee_pos": torch.zeros(64, 3), "gripper": torch.ones(64, 1)}
    out = ProprioNoise(0.05, "cpu")(obs, torch.Generator().manual_seed(0))
    delta = out["qpos"] - home
    assert 0.03 < delta.std().item() < 0.07 and torch.equal(out["gripper"], obs["gripper"])
    assert torch.allclose(out["ee_pos"], JointToEETrajectory()(out["qpos"][:, None])[:, 0], atol=1e-6)
    low = torch.tensor(np.array(robot.JOINT_LIMITS[:, 0]), dtype=torch.float32)
    assert torch.all(out["qpos"] >= low)

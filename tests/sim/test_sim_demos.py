"""Demo recording: HDF5 round trip, summary, failures kept out of the training file, CLI."""

import json

import numpy as np
import pytest

from sim.demos import OBS_KEYS, DemoConfig, iter_demos, load_demos, summarize, write_demos
from vls.cli import main


@pytest.fixture(scope="module")
def touch_demos():
    cfg = DemoConfig(task="touch_cube", episodes=3, seed=7)
    return cfg, list(iter_demos(cfg))


def test_hdf5_round_trip(tmp_path, touch_demos):
    cfg, demos = touch_demos
    assert all(d.success for d in demos)
    n = write_demos(tmp_path / "demos.hdf5", demos, cfg)
    assert n == 3 and not list(tmp_path.glob(".*.tmp"))
    meta, back = load_demos(tmp_path / "demos.hdf5")
    assert meta["n_demos"] == 3 and meta["total"] == sum(d.steps for d in demos)
    assert meta["env_args"]["env_kwargs"] == {"task": "touch_cube", "perturbation": "none",
                                              "control_dt": 0.1}
    assert meta["obs_keys"] == list(OBS_KEYS)
    for demo, rec in zip(demos, back, strict=True):
        N = demo.steps
        assert rec["attrs"]["seed"] == demo.seed and rec["attrs"]["num_samples"] == N
        assert rec["attrs"]["target"] == demo.targets["cube"]
        assert rec["attrs"]["targets"] == demo.targets
        assert rec["attrs"]["task"] == "touch_cube" and rec["attrs"]["control_dt"] == 0.1
        shapes = {k: v.shape for k, v in rec["obs"].items()}
        assert shapes == {"qpos": (N, 7), "gripper": (N, 1), "ee_pos": (N, 3),
                          "objects": (N, 6, 4), "object_mask": (N, 6)}
        assert rec["actions"].shape == (N, 8) and rec["actions"].dtype == np.float32
        np.testing.assert_array_equal(rec["actions"], demo.actions)
        assert rec["dones"].sum() == 1 and rec["dones"][-1] == 1
        assert rec["states"].shape[0] == N


def test_failures_are_summarized_not_written(tmp_path):
    cfg = DemoConfig(task="touch_cube", episodes=2, seed=0, max_steps=4)
    demos = list(iter_demos(cfg))
    assert not any(d.success for d in demos)
    assert "horizon of 4 steps" in demos[0].failure
    assert write_demos(tmp_path / "demos.hdf5", demos, cfg) == 0
    summary = summarize(demos, cfg)
    assert summary["success_rate"] == 0.0 and summary["n_demos"] == 2
    assert {d["seed"] for d in summary["demos"]} == {0, 1}


def test_dart_noise_perturbs_the_approach_and_demos_still_succeed(touch_demos):
    _, nominal = touch_demos
    cfg = DemoConfig(task="touch_cube", episodes=3, seed=7, action_noise=0.01)
    noisy, again = list(iter_demos(cfg)), list(iter_demos(cfg))
    for n, d, d2 in zip(nominal, noisy, again, strict=True):
        assert d.success and d.targets == n.targets
        np.testing.assert_array_equal(d.actions, d2.actions)  # the noise is seeded per demo
        k = min(n.steps, d.steps, 10)  # approach: the executed commands were perturbed
        assert np.abs(d.obs["qpos"][1:k] - n.obs["qpos"][1:k]).max() > 1e-3
        # the labels are the expert's replies to the perturbed states, not the nominal plan
        assert np.abs(d.actions[1:k, :7] - n.actions[1:k, :7]).max() > 1e-3
    with pytest.raises(ValueError, match="action_noise"):
        DemoConfig(action_noise=0.5)


def test_config_names_valid_choices():
    with pytest.raises(ValueError, match=r"unknown task 'touch'; choose from \['place_cube'"):
        DemoConfig(task="touch")
    with pytest.raises(ValueError, match="choose from .*'swap'"):
        DemoConfig(perturbation="shift")


def test_cli_writes_files_and_table(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["demos", "--task", "touch_cube", "--episodes", "2", "--seed", "4",
               "--out", str(out)])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n_demos"] == 2 and [d["seed"] for d in summary["demos"]] == [4, 5]
    assert 0.0 <= summary["success_rate"] <= 1.0 and "target" in summary["demos"][0]
    assert (out / "demos.hdf5").exists() and (out / "config.yaml").exists()
    printed = capsys.readouterr().out
    assert "success rate" in printed and "steps/demo" in printed
    assert main(["demos", "--task", "nope", "--out", str(out)]) == 2
    assert "choose from ['place_cube', 'touch_cube']" in capsys.readouterr().err

"""Checkpoint save/load round trip and the errors for damaged or mismatched checkpoints."""

import json

import numpy as np
import pytest
import torch

from vls.policies import CheckpointError, PolicyConfig, load_policy, make_policy, save_checkpoint
from vls.policies.checkpoint import check_compatible, resolve_checkpoint

TINY = dict(down_dims=[16, 32], obs_hidden=32, cond_dim=32, token_dim=16, time_embed_dim=16, num_train_steps=20,
            num_inference_steps=4)


def obs():
    objects = np.zeros((6, 4), np.float32)
    objects[:2] = [[0.5, 0.1, 0.02, 0], [0.4, -0.1, 0.0, 1]]
    return {"qpos": np.zeros(7, np.float32), "gripper": np.ones(1, np.float32),
            "ee_pos": np.array([0.4, 0, 0.3], np.float32), "objects": objects,
            "object_mask": np.array([1, 1, 0, 0, 0, 0], np.float32)}


@pytest.fixture(params=["diffusion", "flow"])
def saved(request, tmp_path):
    torch.manual_seed(0)
    p = make_policy(PolicyConfig(kind=request.param, **TINY))
    with torch.no_grad():
        p.normalizer.action_low.fill_(-2.0)
        p.normalizer.obj_mean.copy_(torch.tensor([0.5, 0.0, 0.1]))
    out = save_checkpoint(p.eval(), tmp_path / "ckpt", {"training_steps": 0})
    return p, out


def test_round_trip_gives_identical_outputs(saved):
    p, folder = saved
    q = load_policy(folder, "cpu")
    assert q.kind == p.kind and q.cfg == p.cfg
    for k, v in p.state_dict().items():
        assert torch.equal(v, q.state_dict()[k]), k
    # compared frozen to frozen: with parameters that require grad, CPU convolutions may take
    # another kernel even under no_grad (seen here: outputs 7e-5 apart), and a deployed policy is
    # always the loaded, frozen one
    p.requires_grad_(False)
    a = p.sample(obs(), 3, generator=torch.Generator().manual_seed(1))
    b = q.sample(obs(), 3, generator=torch.Generator().manual_seed(1))
    assert torch.equal(a, b)
    assert not any(t.requires_grad for t in q.parameters()), "loaded policies are frozen"
    assert (folder / "provenance.json").exists()
    assert json.loads((folder / "config.json").read_text())["policy"]["kind"] == p.kind


def test_normalization_stats_live_in_the_safetensors(saved):
    from safetensors.torch import load_file

    _, folder = saved
    tensors = load_file(str(folder / "model.safetensors"))
    assert torch.all(tensors["normalizer.action_low"] == -2.0)
    assert "normalizer.obj_mean" in tensors and "normalizer.rel_std" in tensors


def test_truncated_weights_name_the_file(saved):
    _, folder = saved
    w = folder / "model.safetensors"
    w.write_bytes(w.read_bytes()[: w.stat().st_size // 2])
    with pytest.raises(CheckpointError, match="model.safetensors is corrupt or truncated"):
        load_policy(folder)


def test_garbage_weights_name_the_file(saved):
    _, folder = saved
    (folder / "model.safetensors").write_bytes(b"\x00\x01 not a safetensors file")
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_policy(folder)


def test_corrupt_config_names_the_file(saved):
    _, folder = saved
    (folder / "config.json").write_text('{"format": "vls-policy", "version": 1, "pol')
    with pytest.raises(CheckpointError, match="config.json is corrupt"):
        load_policy(folder)


def test_config_that_does_not_fit_the_weights_is_reported(saved):
    _, folder = saved
    cfg = json.loads((folder / "config.json").read_text())
    cfg["policy"]["down_dims"] = [16, 48]
    (folder / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(CheckpointError, match="do not match its config.json: .*shape mismatches"):
        load_policy(folder)


def test_configs_from_before_object_tokens_load_without_them(tmp_path):
    torch.manual_seed(0)
    p = make_policy(PolicyConfig(**{**TINY, "token_dim": 0}))
    folder = save_checkpoint(p, tmp_path / "old")
    cfg = json.loads((folder / "config.json").read_text())
    del cfg["policy"]["token_dim"]
    (folder / "config.json").write_text(json.dumps(cfg))
    q = load_policy(folder)
    assert q.cfg.token_dim == 0
    assert torch.equal(q.sample(obs(), 2, generator=torch.Generator().manual_seed(0)),
                       p.eval().sample(obs(), 2, generator=torch.Generator().manual_seed(0)))


def test_unknown_config_option_is_reported(saved):
    _, folder = saved
    cfg = json.loads((folder / "config.json").read_text())
    cfg["policy"]["dropout"] = 0.1
    (folder / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(CheckpointError, match="unknown option.*dropout"):
        load_policy(folder)


def test_task_shape_mismatch_says_which(saved):
    _, folder = saved
    o = obs()
    o["objects"] = np.zeros((8, 4), np.float32)
    o["object_mask"] = np.zeros(8, np.float32)
    with pytest.raises(CheckpointError, match="'objects' has shape \\(8, 4\\).*trained on \\(6, 4\\)"):
        load_policy(folder, obs=o)
    p = load_policy(folder, obs=obs(), action_dim=8)
    with pytest.raises(CheckpointError, match="8-D actions but the task takes 7-D"):
        check_compatible(p, action_dim=7)


def test_missing_checkpoints_list_the_bundled_ones(tmp_path):
    with pytest.raises(FileNotFoundError, match="no checkpoint 'nonexistent_policy'.*available"):
        load_policy("nonexistent_policy")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_policy(tmp_path / "nowhere" / "ckpt")
    (tmp_path / "empty").mkdir()
    with pytest.raises(CheckpointError, match="config.json is missing"):
        load_policy(tmp_path / "empty")


@pytest.mark.parametrize("name", ["diffusion_touch_cube", "flow_touch_cube", "diffusion_place_cube",
                                  "flow_place_cube"])
def test_bundled_checkpoints_fit_their_task_and_sample_in_range(name):
    from sim import make_env, robot

    kind, task = name.split("_", 1)
    env = make_env(task, seed=0)
    ob = env.reset(seed=0)
    policy = load_policy(name, obs=ob, action_dim=8)
    assert policy.kind == kind and policy.horizon == 16 and policy.n_action_steps == 8
    prov = json.loads((resolve_checkpoint(name) / "provenance.json").read_text())
    assert prov["data_attrs"]["task"] == task and len(prov["data_sha256"]) == 64
    gen = torch.Generator().manual_seed(0)
    chunk = policy.sample(ob, 4, generator=gen)
    again = policy.sample(ob, 4, generator=torch.Generator().manual_seed(0))
    assert chunk.shape == (4, 16, 8) and torch.isfinite(chunk).all()
    assert torch.equal(chunk, again)
    limits = torch.tensor(np.array(robot.JOINT_LIMITS), dtype=chunk.dtype)
    assert ((chunk[..., :7] >= limits[:, 0] - 0.1) & (chunk[..., :7] <= limits[:, 1] + 0.1)).all()
    assert ((chunk[..., 7] > -0.2) & (chunk[..., 7] < 1.2)).all()  # gripper command 0 closed .. 1 open
    env.close()

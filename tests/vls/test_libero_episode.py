"""A LIBERO episode through the one agent: the world seam, perception on LIBERO renders, the mock
planner grounding the instruction's bowl, EE-delta steering, and an exact offline replay.
Slow (a LIBERO scene loads in seconds); fails, not skips, where LIBERO is missing (`make test`
installs it)."""

import pytest
import torch

from sim.libero import require_libero
from vls.policies import PolicyConfig, make_policy, save_checkpoint
from vls.replay import replay_episode
from vls.run_config import build_run_config
from vls.runner import run_episodes


@pytest.mark.slow
def test_a_libero_episode_is_steered_recorded_and_replayed_exactly(tmp_path):
    require_libero()  # not installed: an ImportError naming the install command, not a skip
    torch.manual_seed(0)
    policy = make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32, time_embed_dim=16,
                                      action_dim=7, max_objects=8, n_action_steps=8))
    ckpt = save_checkpoint(policy, tmp_path / "ckpt", provenance={"test": True})
    cfg = build_run_config(None, [f"policy={ckpt}", "task=libero_spatial/0", "method=vls", "preset=libero_pro",
                                  "steering.batch_size=3", "steering.num_steps=2", "steering.mcmc_steps=1",
                                  "max_steps=16", "video.enabled=false", "seed=0"])
    episode = run_episodes(cfg, tmp_path / "run", progress=False)["episodes"][0]
    assert episode["error"] is None and episode["steered"] and episode["steps"] == 16
    # "the black bowl between the plate and the ramekin": grounded from the keypoints' objects
    assert set(episode["targets"]) == {"bowl", "plate"} and episode["targets"]["plate"] == "plate"
    replay = replay_episode(tmp_path / "run" / "episodes" / "0000")
    assert replay["identical"], {k: v for k, v in replay.items() if k != "per_chunk"}

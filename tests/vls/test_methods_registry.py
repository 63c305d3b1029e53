"""The plug-in seam (vls.methods.registry): names reach the one method registry, the agent
dispatches to a plug-in's sampler, and a plug-in episode replays exactly (tiny untrained models:
the wiring is under test here, not success)."""

from __future__ import annotations

import json

import pytest
import torch

from vls.methods import PLUGINS, register_plugin
from vls.steering.methods import METHODS, resolve_method

NAMES = ["gpc", "gpc-vls", "hybrid", "hybrid-vls", "fm-steer", "vls-fm-select", "resvla", "resvla-vls"]


def test_plug_in_names_are_methods_with_the_config_of_the_method_they_run_like():
    assert set(NAMES) <= set(PLUGINS) and set(NAMES) <= set(METHODS)
    assert resolve_method("gpc")[0] == resolve_method("base")[0]
    assert resolve_method("gpc-vls")[0] == resolve_method("vls")[0]
    with pytest.raises(ValueError, match="already registered"):
        register_plugin("gpc", like="base", build=lambda *a: None)
    with pytest.raises(ValueError, match="unknown method"):
        register_plugin("new-thing", like="nonsense", build=lambda *a: None)


def test_method_configs_are_validated():
    from vls.methods import FMSteerConfig, GPCConfig, HybridConfig, ResVLAConfig

    for bad in (lambda: GPCConfig(weight=1.5), lambda: GPCConfig(search_grid=[0.2, 2.0]),
                lambda: HybridConfig(threshold=-0.1), lambda: FMSteerConfig(candidates=0),
                lambda: FMSteerConfig(refine_from=0.0), lambda: ResVLAConfig(num_steps=-1)):
        with pytest.raises(ValueError, match="methods\\."):
            bad()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from vls.methods.nets import ARHead, FlowMLP, QNet, save_head
    from vls.methods.resvla import AnchorHead
    from vls.policies import PolicyConfig, make_policy, save_checkpoint

    torch.manual_seed(0)
    root = tmp_path_factory.mktemp("methods")
    policy = make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32, time_embed_dim=16,
                                      n_action_steps=8))
    ckpt = str(save_checkpoint(policy, root / "tiny", provenance={"test": True}))
    F, T, D = 32, 16, 8
    save_head(root / "ar", "hybrid-ar", ckpt, {"cond_dim": F, "horizon": T, "action_dim": D, "bins": 8,
                                                "hidden": 16, "bound": 1.0},
              {"head": ARHead(F, T, D, bins=8, hidden=16)})
    save_head(root / "fm", "fm-steer", ckpt, {"cond_dim": F, "horizon": T, "action_dim": D, "q_hidden": 16,
                                               "lite_hidden": 16},
              {"q": QNet(F, T, D, hidden=16), "lite": FlowMLP(F, T, D, hidden=16)})
    save_head(root / "res", "resvla", ckpt, {"cond_dim": F, "horizon": T, "action_dim": D, "k": 2, "sigma": 0.5,
                                              "anchor_hidden": 16, "flow_hidden": 16},
              {"anchor": AnchorHead(F, T, D, 2, hidden=16), "flow": FlowMLP(F + T * D, T, D, hidden=16)})
    return {"ckpt": ckpt, "ar": str(root / "ar"), "fm": str(root / "fm"), "res": str(root / "res")}


@pytest.mark.parametrize("method", ["gpc-vls", "hybrid-vls", "fm-steer", "resvla-vls"])
def test_a_plug_in_episode_runs_through_the_agent_and_replays_exactly(tmp_path, tiny, method):
    from vls.recording import read_recording
    from vls.replay import replay_episode
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    cfg = build_run_config(None, [
        f"policy={tiny['ckpt']}", "steering.batch_size=3", "steering.num_steps=2", "steering.mcmc_steps=1",
        "max_steps=24", "video.enabled=false", f"method={method}", "seed=3",
        f"methods.gpc.partner={tiny['ckpt']}", f"methods.hybrid.checkpoint={tiny['ar']}",
        f"methods.fm_steer.checkpoint={tiny['fm']}", "methods.fm_steer.candidates=3",
        f"methods.resvla.checkpoint={tiny['res']}"])
    summary = run_episodes(cfg, tmp_path, progress=False)
    ep = summary["episodes"][0]
    assert ep["error"] is None, ep["error"]
    folder = tmp_path / "episodes" / "0000"
    rec = read_recording(folder)
    keys = {"hybrid-vls": "hybrid_confidence", "fm-steer": "fm_q_best", "resvla-vls": "resvla_anchor_rms"}
    if method in keys:
        assert keys[method] in rec.chunks[0]["trace"]
    if method == "fm-steer":  # a proposal, then a carried-on chunk refined on the new observation
        assert [float(c["trace"]["fm_proposed"]) for c in rec.chunks[:2]] == [1.0, 0.0]
    result = replay_episode(folder)
    assert result["identical"], json.dumps({k: v for k, v in result.items() if k != "per_chunk"}, default=str)

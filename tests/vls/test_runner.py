"""The episode runner: config resolution, instruction targets, seeds, and tiny end-to-end episodes
(an untrained tiny policy: the loop, files and replay are under test here, not success rates)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim import resolve_targets
from vls.config import to_dict
from vls.run_config import build_run_config, chunk_seed
from vls.runner import format_summary, run_episodes


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    import torch

    from vls.policies import PolicyConfig, make_policy, save_checkpoint

    torch.manual_seed(0)
    policy = make_policy(PolicyConfig(down_dims=[16, 32], obs_hidden=32, cond_dim=32, time_embed_dim=16,
                                      n_action_steps=8))
    return str(save_checkpoint(policy, tmp_path_factory.mktemp("ckpt") / "tiny", provenance={"test": True}))


def _tiny(ckpt: str, *extra: str):
    return build_run_config(None, [f"policy={ckpt}", "steering.batch_size=3", "steering.num_steps=2",
                                   "steering.mcmc_steps=1", "max_steps=16", "video.scale=1", *extra])


def test_config_layers_and_presets(tmp_path):
    cfg = build_run_config(None, ["preset=calvin", "steering.num_steps=7"])
    assert cfg.steering.batch_size == 20 and cfg.steering.mcmc_steps == 4  # from the preset
    assert cfg.steering.num_steps == 7  # --set wins over the preset
    again = build_run_config(None, [], base=to_dict(cfg))  # a recorded config is not re-preset
    assert again.steering.num_steps == 7 and again.preset == "calvin"
    f = tmp_path / "run.yaml"
    f.write_text("method: vls-no-fk\nsteering: {batch_size: 6}\n")
    cfg = build_run_config(f, ["episodes=3"])
    assert (cfg.method, cfg.steering.batch_size, cfg.episodes) == ("vls-no-fk", 6, 3)
    assert cfg.checkpoint == "diffusion_touch_cube"
    with pytest.raises(ValueError, match="unknown method 'vls-fast'"):
        build_run_config(None, ["method=vls-fast"])
    with pytest.raises(ValueError, match="unknown task"):
        build_run_config(None, ["task=juggle"])
    with pytest.raises(ValueError, match="unknown option"):
        build_run_config(None, ["steering.batchsize=3"])


def test_instruction_sets_the_judged_targets():
    assert resolve_targets("touch_cube", "tap the blue block") == {"cube": "blue cube"}
    assert resolve_targets("place_cube", "put the green cube onto the blue plate") == {
        "cube": "green cube", "plate": "blue plate"}
    assert resolve_targets("touch_cube", "") is None
    assert resolve_targets("touch_cube", "anything", {"cube": "red cube"}) == {"cube": "red cube"}
    with pytest.raises(ValueError, match="names no object"):
        build_run_config(None, ["instruction=touch the purple sphere"])
    # the world reads words the mock VLM does not: the run is accepted, its judge is the world's
    assert build_run_config(None, ["instruction=press the crimson block", "vlm.backend=openai"]).instruction


def test_chunk_seeds_are_fixed_and_distinct():
    seeds = [chunk_seed(s, c) for s in range(5) for c in range(20)]
    assert len(set(seeds)) == len(seeds) and all(0 <= s < 2**63 for s in seeds)
    assert chunk_seed(3, 4) == chunk_seed(3, 4)


def test_joint_step_limit_is_validated():
    with pytest.raises(ValueError, match="max_joint_step"):
        build_run_config(None, ["max_joint_step=-0.1"])


def test_executed_joint_targets_respect_the_step_limit(tmp_path, tiny_checkpoint):
    from vls.recording import read_recording

    cfg = _tiny(tiny_checkpoint, "method=vls", "seed=2", "video.enabled=false", "max_joint_step=0.02")
    run_episodes(cfg, tmp_path, progress=False)
    rec = read_recording(tmp_path / "episodes" / "0000")
    steps = rec["steps"]
    sent = np.concatenate([steps["obs"]["qpos"][:1], steps["action"][:, :7]])
    assert np.abs(np.diff(sent, axis=0)).max() <= 0.02 + 1e-6
    chunk = rec.chunks[0]["chunk"]
    assert np.abs(chunk[0, :7] - steps["obs"]["qpos"][0]).max() > 0.02, "the limit was exercised"


def test_base_episodes_write_every_output_and_replay_exactly(tmp_path, tiny_checkpoint):
    from vls.replay import replay_episode

    cfg = _tiny(tiny_checkpoint, "method=base", "episodes=2", "seed=5")
    summary = run_episodes(cfg, tmp_path, progress=False)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["n_episodes"] == 2 and saved["method"] == "base"
    assert set(saved) == {"success_rate", "n_episodes", "method", "unsteered", "episodes", "config"}
    assert saved["unsteered"] == 0  # base is never counted as unsteered
    ep = saved["episodes"][0]
    assert {"seed", "success", "steps", "vlm_queries", "stages", "outcome", "chunk_ms_median", "error"} <= set(ep)
    assert ep["seed"] == 5 and ep["error"] is None and ep["vlm_queries"] == 0 and 0 < ep["steps"] <= 16
    assert "touched" in ep["outcome"]
    assert (tmp_path / "config.yaml").exists()
    folder = tmp_path / "episodes" / "0000"
    for name in ("recording.h5", "video.mp4", "keypoints.png", "transcript.json", "episode.json"):
        assert (folder / name).stat().st_size > 0, name
    assert summary["episodes"][1]["seed"] == 6
    result = replay_episode(folder)
    assert result["identical"] and result["max_abs_action_diff"] == 0.0
    assert result["chunks"] == json.loads((folder / "episode.json").read_text())["chunks"]


def test_steered_episode_replays_exactly_and_what_if_differs(tmp_path, tiny_checkpoint):
    from vls.recording import read_recording
    from vls.replay import replay_episode

    cfg = _tiny(tiny_checkpoint, "method=vls", "seed=2", "video.enabled=false")
    summary = run_episodes(cfg, tmp_path, progress=False)
    ep = summary["episodes"][0]
    assert ep["error"] is None and ep["steered"] and ep["vlm_queries"] >= 1 and ep["stages"][0] == 1
    folder = tmp_path / "episodes" / "0000"
    rec = read_recording(folder)
    assert rec["programs"][0]["source"].count("def stage") >= 1
    assert rec.chunks[0]["particles"].shape == (3, 16, 8) and np.isfinite(rec.chunks[0]["rewards"]).all()
    transcript = json.loads((folder / "transcript.json").read_text())
    assert transcript["exchanges"][0]["verdict"] == "accepted"
    exact = replay_episode(folder)
    assert exact["identical"], {k: v for k, v in exact.items() if k != "per_chunk"}
    assert exact["program_identical"] and exact["perception_identical"] and exact["controller_identical"]
    what_if = replay_episode(folder, ["steering.lambda_max=0.0"])
    assert what_if["mode"] == "what-if" and not what_if["identical"]
    assert what_if["max_abs_action_diff"] > 0 and what_if["summary"]["chunks_changed"] >= 1


def test_object_hidden_by_a_distractor_runs_unsteered_instead_of_crashing(tmp_path, tiny_checkpoint):
    # distractor scene 1011: a distractor hides the green cube from the front camera (the
    # wrist camera of the default perception sees it)
    cfg = _tiny(tiny_checkpoint, "method=vls", "task=touch_cube", "perturbation=distractor", "seed=1011",
                "instruction=touch the green cube", "video.enabled=false", "record=false",
                "perception.cameras=[front]")
    summary = run_episodes(cfg, tmp_path, progress=False)
    ep = summary["episodes"][0]
    assert ep["error"] is None and not ep["steered"] and ep["steps"] > 0
    assert any("no keypoints for 'green cube'" in n for n in ep["notes"])
    assert any("ran unsteered" in n for n in ep["notes"])
    assert summary["unsteered"] == 1 and "1/1 episodes ran UNSTEERED" in format_summary(summary)


def test_a_retried_grasp_perceives_again_opens_the_gripper_and_replays_exactly(
        tmp_path, tiny_checkpoint, monkeypatch):
    """While a grasp is retried the runner looks again when the retry starts and executes the
    chunks with the gripper commanded open; the recording keeps both looks and replay redoes
    them. The retry is forced from the third chunk on (a real one needs a grasp that misses,
    which a tiny policy cannot be relied on for)."""
    import vls.video
    from perception.keypoints import follow_centres
    from perception.pipeline import perceive
    from vls.controller import StageController
    from vls.recording import read_recording
    from vls.replay import _config, _look, replay_episode

    monkeypatch.setattr(StageController, "reopen", property(lambda self: self._chunks >= 2))
    drawn = []  # the keypoints drawn on each video frame
    draw = vls.video.draw_overlay
    monkeypatch.setattr(vls.video, "draw_overlay",
                        lambda *a, keypoints=None, **kw: drawn.append(keypoints) or draw(*a, keypoints=keypoints, **kw))
    cfg = _tiny(tiny_checkpoint, "method=vls", "seed=3", "max_steps=32")
    assert cfg.reperceive_on_retry and cfg.open_on_retry  # the defaults
    summary = run_episodes(cfg, tmp_path, progress=False)
    assert summary["episodes"][0]["error"] is None
    folder = tmp_path / "episodes" / "0000"
    rec = read_recording(folder)
    assert [int(p["step"]) for p in rec.perception] == [0, 16]  # after chunk 1, before chunk 2
    # the video draws the keypoints steering uses: the first look's, then the followed ones
    def keypoints_of(i):
        look, p = _look(rec, i)
        g2o = {int(k): v for k, v in p["keypoints"]["geom_to_object"].items()}
        return perceive(look.frames, look.cameras, recorded_cfg.perception, objects=rec.meta["objects"],
                        geom_to_object=g2o)

    recorded_cfg = _config(rec, [])  # perception's box resolved to the world's

    first, later = keypoints_of(0), keypoints_of(1)
    followed = follow_centres(first.xyz, list(first.labels), first.centres, {**first.centres, **later.centres})
    assert len(drawn) == 33 and not np.allclose(first.xyz, followed)
    assert all(np.allclose(k, first.xyz) for k in drawn[:16])
    assert all(np.allclose(k, followed) for k in drawn[16:])
    assert [c.get("grasp_goal") for c in rec.chunks] == ["closed", "closed", "open", "open"]
    assert [c["grasp_hold"] for c in rec.chunks] == [0.0, 0.0, 0.05, 0.05]
    executed = np.asarray(rec["steps"]["action"])[:, -1]
    planned = np.concatenate([np.asarray(c["chunk"])[:8, -1] for c in rec.chunks])
    np.testing.assert_allclose(executed[:16], planned[:16])  # the policy's own commands
    assert np.all(executed[16:] == 1.0) and not np.allclose(planned[16:], 1.0)  # open while retried
    exact = replay_episode(folder)
    assert exact["identical"] and exact["perception_identical"], {k: v for k, v in exact.items() if k != "per_chunk"}
    off = run_episodes(_tiny(tiny_checkpoint, "method=vls", "seed=3", "max_steps=32", "video.enabled=false",
                             "reperceive_on_retry=false", "open_on_retry=false"), tmp_path / "off", progress=False)
    assert off["episodes"][0]["error"] is None
    rec_off = read_recording(tmp_path / "off" / "episodes" / "0000")
    assert len(rec_off.perception) == 1
    planned_off = np.concatenate([np.asarray(c["chunk"])[:8, -1] for c in rec_off.chunks])
    np.testing.assert_allclose(np.asarray(rec_off["steps"]["action"])[:, -1], planned_off)


def test_followed_keypoints_keep_an_unseen_objects_latest_centre():
    """A later look that misses an object (the arm hides it) leaves that object's keypoints at
    its latest known centre; a seen object's keypoints move with its centre."""
    from perception.keypoints import follow_centres

    xyz0 = np.array([[0.5, 0.0, 0.04], [0.3, 0.2, 0.01], [0.31, 0.21, 0.01]])
    labels = ["red cube", "green plate", "green plate"]
    centres = {"red cube": [0.5, 0.0, 0.02], "green plate": [0.3, 0.2, 0.0]}
    latest = {**centres, "red cube": [0.45, -0.1, 0.02]}  # the second look saw the cube moved
    latest.update({"green plate": [0.3, 0.25, 0.0]})      # a third saw only the plate
    xyz = follow_centres(xyz0, labels, centres, latest)
    np.testing.assert_allclose(xyz[0], [0.45, -0.1, 0.04], atol=1e-6)
    np.testing.assert_allclose(xyz[1:], xyz0[1:] + [0.0, 0.05, 0.0], atol=1e-6)


def test_the_worlds_box_fills_only_a_perception_box_left_unset():
    import dataclasses
    from types import SimpleNamespace

    from vls.run_config import build_run_config
    from vls.runner import with_world_workspace

    world = SimpleNamespace(workspace_bounds=[[-0.55, 0.35], [-0.5, 0.5], [0.86, 1.5]])
    cfg = build_run_config(None, [])
    assert cfg.perception.workspace_bounds is None           # default: the world's box
    assert with_world_workspace(cfg, world).perception.workspace_bounds == world.workspace_bounds
    mine = [[0.12, 1.1], [-0.8, 0.8], [-0.02, 0.6]]          # a box set by hand is kept, whatever it is
    cfg = dataclasses.replace(cfg, perception=dataclasses.replace(cfg.perception, workspace_bounds=mine))
    assert with_world_workspace(cfg, world).perception.workspace_bounds == mine


def test_perceiving_without_a_box_is_a_clear_error():
    import numpy as np

    from perception.pipeline import PerceptionConfig, PerceptionError, perceive

    with pytest.raises(PerceptionError, match="workspace_bounds is null"):
        perceive({"front": {"rgb": np.zeros((8, 8, 3), np.uint8)}}, {}, PerceptionConfig(), objects=["cube"])

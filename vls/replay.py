"""Offline replay of a recorded episode: perception, reward programs and the sampler, no simulator.

``replay_episode(folder)`` reads ``recording.h5`` and re-runs, on the recorded inputs:

1. perception on the recorded camera frames and camera parameters (must give the recorded
   keypoints);
2. reward generation through the ``replay`` VLM backend answering from the recorded transcript,
   so the same program source passes the sandbox again;
3. for every chunk, the sampler on the recorded observation with the recorded per-chunk seed,
   at the stage and λ the re-run controller chooses (fed the recomputed chunk rewards, the
   recorded gripper state and the recorded stage-query images).

Exact replay reports whether every chunk, stage and λ came out bit-identical (it does on CPU
with the same thread count). With overrides (``--set steering.lambda_max=10``,
``--set method=vls-no-fk`` ...) the same scenes are re-decided under other settings: a *what-if*
replay that reports, per chunk, how far the chosen chunk moved and how its reward changed under
the recorded stage's program. The observations stay the recorded ones, so a what-if replay tells
what the sampler would have chosen at each recorded moment, not how the episode would have gone.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from vls.recording import Recording, RecordingError, read_recording

logger = logging.getLogger(__name__)


def _config(rec: Recording, overrides: list[str], config_file: str | Path | None = None):
    from vls.runner import build_run_config

    try:
        base = rec.meta["config"]
    except KeyError as exc:
        raise RecordingError(f"recording {rec.path} has no meta/config; it was not written by vls run") from exc
    return build_run_config(config_file, overrides, base=base)


def _perceive(rec: Recording, cfg, index: int = 0):
    """Perception re-run on the frames of the recording's perception call ``index``:
    (keypoints, that call's record); whether they equal the recorded keypoints is checked by
    the caller."""
    from perception.pipeline import perceive

    if len(rec.perception) <= index:
        raise RecordingError(f"recording {rec.path} holds no perception frames")
    p = rec.perception[index]
    cams = {n: SimpleNamespace(K=np.asarray(c["K"]), T_world_cam=np.asarray(c["T_world_cam"]))
            for n, c in p["camera"].items()}
    g2o = {int(k): v for k, v in p["keypoints"]["geom_to_object"].items()}
    kp = perceive(p["frames"], cams, cfg.perception, objects=rec.meta["objects"], geom_to_object=g2o)
    return kp, p


def _same_keypoints(kp, recorded: dict) -> bool:
    return (list(kp.labels) == list(recorded["labels"])
            and np.array_equal(np.asarray(kp.xyz, np.float64), np.asarray(recorded["xyz"])))


def _max_abs(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape != b.shape:
        return math.inf
    return float(np.max(np.abs(a - b))) if a.size else 0.0


def replay_episode(folder: str | Path, overrides: list[str] | None = None, *, device: str | None = None,
                   config_file: str | Path | None = None) -> dict[str, Any]:
    """Re-run a recorded episode's decisions; returns the ``replay.json`` document.

    Keys: ``identical`` (every chunk, stage and λ bit-equal, perception and program equal),
    ``max_abs_action_diff``, ``chunks``, ``mode`` ("exact" or "what-if"), ``overrides``,
    ``perception_identical``, ``program_identical``, ``controller_identical``, ``per_chunk``
    (index, action diff, EE diff, recorded/new reward, stage and λ) and, for what-if replays,
    ``summary`` (mean reward change, chunks whose choice changed).
    """
    import torch

    from perception.annotate import annotate
    from rewards.vlm import RewardGenerationFailed, RewardRequest, Transcript, VLMConfig, make_vlm
    from vls.controller import StageController
    from vls.runner import (
        Parts,
        followed_keypoints,
        grasp_hold_for,
        sample_chunk,
        selected_trajectory,
        stage_request,
        uses_rewards,
    )
    from vls.steering import resolve_method

    overrides = list(overrides or [])
    rec = read_recording(folder)
    meta = rec.meta
    cfg = _config(rec, overrides, config_file)
    if device is not None:
        cfg.device = device
    torch.set_num_threads(int(meta.get("threads", cfg.threads)))
    what_if = bool(overrides) or config_file is not None

    from vls.policies import load_policy
    from vls.policies.adapters import JointToEETrajectory

    parts = Parts(policy=load_policy(cfg.checkpoint, cfg.device), adapter=JointToEETrajectory(cfg.device),
                  vlm=None, device=cfg.device)
    policy, adapter = parts.policy, parts.adapter

    # 1. perception from the recorded frames
    kp, p0 = _perceive(rec, cfg)
    perception_identical = _same_keypoints(kp, p0["keypoints"])
    annotated = annotate(p0["frames"][kp.camera]["rgb"], kp.pixels, masks=kp.masks)
    kp_t = torch.as_tensor(np.asarray(kp.xyz), dtype=torch.float32, device=cfg.device)
    centres = dict(kp.centres)  # as the runner: each object's latest centre estimate

    # 2. reward programs, the VLM answering from the recording
    steer_cfg, ctrl_cfg = resolve_method(cfg.method, cfg.steering, cfg.controller)
    base_cfg, _ = resolve_method("base", cfg.steering, cfg.controller)
    instruction = meta["instruction"]
    program, stage_names, source = None, [], None
    vlm = None
    needs = uses_rewards(steer_cfg) or bool(rec["programs"])  # what-if base still scores chunks
    if needs:
        vlm = make_vlm(VLMConfig(backend="replay", max_repairs=cfg.vlm.max_repairs,
                                 send_images=cfg.vlm.send_images, patterns=list(cfg.vlm.patterns)),
                       transcript=Transcript.from_dicts(list(rec["vlm"]), source=str(rec.path)))
        try:
            resp = vlm.generate_rewards(RewardRequest(instruction, kp.xyz, kp.labels, annotated,
                                                      horizon=int(meta["horizon"]), centres=kp.centres))
            program, stage_names, source = resp.program, list(resp.stages), resp.source
        except RewardGenerationFailed as exc:
            logger.info("reward generation fails in replay as well: %s", exc)
    recorded_source = rec["programs"][0]["source"] if rec["programs"] else None
    program_identical = source == recorded_source
    steered = program is not None and uses_rewards(steer_cfg)

    # 3. controller with stage queries answered from the recording
    events = [e for e in rec["stage_events"] if "image" in e]
    images = iter([np.asarray(e["image"]) for e in events])

    def ask(q):
        image = next(images, None)
        if image is None:
            raise RuntimeError("no recorded stage-query image left (what-if replay asked more often)")
        return vlm.stage_query(stage_request(instruction, stage_names, q, kp.labels, annotated, image))

    controller = (StageController(ctrl_cfg, program.num_stages, lambda_max=steer_cfg.lambda_max, stage_query=ask)
                  if steered else None)

    per_chunk: list[dict[str, Any]] = []
    max_diff, controller_identical = 0.0, True
    later_perception = {int(p_rec["step"]): i for i, p_rec in enumerate(rec.perception) if i > 0}
    for c in rec.chunks:
        if int(c["step"]) in later_perception:  # the run perceived again before this chunk
            kp_new, p_rec = _perceive(rec, cfg, later_perception[int(c["step"])])
            perception_identical &= _same_keypoints(kp_new, p_rec["keypoints"])
            centres.update(kp_new.centres)
            kp_t = followed_keypoints(kp, centres, cfg.device)
        stage = controller.stage if controller else 0
        lam = controller.lam if controller else 0.0
        score_stage = stage or (program.num_stages if steered else 0)
        obs = {k: np.asarray(v) for k, v in c["obs"].items()}
        hold, hold_goal = grasp_hold_for(steer_cfg, controller)
        res, ms = sample_chunk(policy, adapter, program if steered else None, kp_t, obs, score_stage, lam,
                               steer_cfg if steered else base_cfg, int(c["seed"]), cfg.device, hold, hold_goal)
        chunk = res.chunk.detach().cpu().numpy().astype(np.float64)
        recorded = np.asarray(c["chunk"], np.float64)
        diff = _max_abs(chunk, recorded)
        max_diff = max(max_diff, diff)
        same_ctrl = (stage == int(c["stage"]) and float(lam) == float(c["lam"])
                     and hold == float(c.get("grasp_hold", 0.0))
                     and (hold == 0.0 or hold_goal == c.get("grasp_goal", "closed")))
        controller_identical &= same_ctrl
        row = {"index": int(c["index"]), "step": int(c["step"]), "max_abs_action_diff": diff,
               "stage": stage, "recorded_stage": int(c["stage"]), "lam": float(lam),
               "recorded_lam": float(c["lam"]), "ms": ms}
        if program is not None:  # both chunks under the recorded stage's program
            s_rec = int(c["score_stage"]) or program.num_stages
            with torch.no_grad():
                both = torch.as_tensor(np.stack([recorded, chunk]), dtype=torch.float32, device=cfg.device)
                traj = adapter(both)
                r = program.reward(s_rec, kp_t, traj).detach().cpu().numpy()
            row.update(recorded_reward=float(r[0]), new_reward=float(r[1]),
                       ee_diff_m=float(np.max(np.linalg.norm(
                           np.asarray(c["selected_traj"]) - selected_trajectory(res, adapter), axis=-1))))
        per_chunk.append(row)
        if controller:
            controller.observe(res.reward, gripper=float(c["gripper_after"]))

    identical = (max_diff == 0.0 and controller_identical and perception_identical and program_identical
                 and len(per_chunk) == len(rec.chunks))
    out: dict[str, Any] = {
        "identical": bool(identical), "max_abs_action_diff": float(max_diff), "chunks": len(per_chunk),
        "mode": "what-if" if what_if else "exact", "overrides": overrides,
        "config_file": None if config_file is None else str(config_file),
        "perception_identical": bool(perception_identical), "program_identical": bool(program_identical),
        "controller_identical": bool(controller_identical), "recording": str(rec.path),
        "checksum": rec.checksum, "per_chunk": per_chunk,
    }
    if what_if and per_chunk and program is not None:
        dr = [r["new_reward"] - r["recorded_reward"] for r in per_chunk]
        out["summary"] = {
            "chunks_changed": sum(r["max_abs_action_diff"] > 1e-6 for r in per_chunk),
            "mean_reward_recorded": float(np.mean([r["recorded_reward"] for r in per_chunk])),
            "mean_reward_new": float(np.mean([r["new_reward"] for r in per_chunk])),
            "mean_reward_change": float(np.mean(dr)),
            "chunks_with_higher_reward": sum(d > 0 for d in dr),
            "stage_changes": sum(r["stage"] != r["recorded_stage"] for r in per_chunk),
            "mean_ee_diff_m": float(np.mean([r["ee_diff_m"] for r in per_chunk])),
        }
    return out


def write_replay(result: dict[str, Any], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
    return path

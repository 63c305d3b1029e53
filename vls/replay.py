"""Offline replay of a recorded episode: perception, reward programs and the sampler, no simulator.

``replay_episode(folder)`` reads ``recording.h5`` and re-runs, on the recorded inputs:

1. perception on the recorded camera frames and camera parameters (must give the recorded
   keypoints);
2. reward generation through the ``replay`` VLM backend answering from the recorded transcript,
   so the same program source passes the sandbox again; the request carries the recorded robot
   base (``meta/robot_base``; a recording from before it had none: the origin, facing +x);
3. for every chunk, the same ``vls.agent.SteeredAgent`` that ``vls run`` drives, fed the
   recorded observation and per-chunk seed; its controller is fed the recomputed chunk rewards,
   the recorded gripper state, the recorded stage-query images and the recorded later looks.

Exact replay reports whether every chunk, stage and guidance weight came out bit-identical (it does on CPU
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

from sim.world import ROBOT_AT_ORIGIN, RobotBase
from vls.agent import Look, SteeredAgent, uses_rewards
from vls.recording import Recording, RecordingError, read_recording

logger = logging.getLogger(__name__)


def _config(rec: Recording, overrides: list[str], config_file: str | Path | None = None):
    from vls.run_config import build_run_config

    try:
        base = rec.meta["config"]
    except KeyError as exc:
        raise RecordingError(f"recording {rec.path} has no meta/config; it was not written by vls run") from exc
    # recorded before the adapter's kinematics was an option: pytorch-kinematics' chain
    base = {"kinematics": "pk", **base}
    return build_run_config(config_file, overrides, base=base)


def _look(rec: Recording, index: int) -> tuple[Look, dict]:
    """The recording's perception call ``index`` as a ``Look``, and its record."""
    if len(rec.perception) <= index:
        raise RecordingError(f"recording {rec.path} holds no perception frames (call {index})")
    p = rec.perception[index]
    cams = {n: SimpleNamespace(K=np.asarray(c["K"]), T_world_cam=np.asarray(c["T_world_cam"]))
            for n, c in p["camera"].items()}
    return Look(p["frames"], cams), p


def _robot_base(rec: Recording) -> RobotBase:
    """The world's robot base as recorded; the origin facing +x (the tabletop's) in a recording
    made before the runner stored it."""
    base = rec.meta.get("robot_base")
    if base is None:
        return ROBOT_AT_ORIGIN
    try:
        return RobotBase(base["position"], base["yaw"])
    except (KeyError, TypeError, ValueError) as exc:
        raise RecordingError(f"recording {rec.path}: meta/robot_base must be {{'position': [x, y, z], "
                             f"'yaw': radians}}, got {base!r}") from exc


def _same_keypoints(kp, recorded: dict) -> bool:
    return (list(kp.labels) == list(recorded["labels"])
            and np.array_equal(np.asarray(kp.xyz, np.float64), np.asarray(recorded["xyz"])))


def _max_abs(a: np.ndarray, b: np.ndarray) -> float:
    if a.shape != b.shape:
        return math.inf
    return float(np.max(np.abs(a - b))) if a.size else 0.0


def _same_guidance(d, recorded: dict) -> bool:
    """The chunk's guidance equals the recorded one: its unitless weight, bit for bit; in a
    recording made before the controller emitted a weight (no ``guidance_weight``), its λ to
    1e-12 relative: ``w · λ_max`` rounds in the last bit unlike the old ``λ_max / (1 + e^-z)``.
    The chunks themselves are compared bit for bit either way."""
    if "guidance_weight" in recorded:
        return d.guidance_weight == float(recorded["guidance_weight"])
    return math.isclose(d.lam, float(recorded["lam"]), rel_tol=1e-12, abs_tol=0.0)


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

    from rewards.vlm import Transcript, VLMConfig, make_vlm
    from sim import world_for
    from vls.policies import load_policy
    from vls.steering import resolve_method

    overrides = list(overrides or [])
    rec = read_recording(folder)
    meta = rec.meta
    cfg = _config(rec, overrides, config_file)
    if device is not None:
        cfg.device = device
    torch.set_num_threads(int(meta.get("threads", cfg.threads)))
    what_if = bool(overrides) or config_file is not None

    steer_cfg, _ = resolve_method(cfg.method, cfg.steering, cfg.controller)
    want_program = uses_rewards(steer_cfg) or bool(rec["programs"])  # what-if base still scores chunks
    vlm = make_vlm(VLMConfig(backend="replay", max_repairs=cfg.vlm.max_repairs, send_images=cfg.vlm.send_images,
                             patterns=list(cfg.vlm.patterns)),
                   transcript=Transcript.from_dicts(list(rec["vlm"]), source=str(rec.path)))
    policy = load_policy(cfg.checkpoint, cfg.device)
    agent = SteeredAgent(cfg, policy, vlm, world_for(meta["task"]).action_space(meta["task"]),
                         device=cfg.device, want_program=want_program)

    # the stage-query images and the later looks, in the order the run asked for them
    images = iter([np.asarray(e["image"]) for e in rec["stage_events"] if "image" in e])
    later = iter(range(1, len(rec.perception)))
    later_looks: list[dict] = []

    def stage_image() -> np.ndarray:
        image = next(images, None)
        if image is None:
            raise RuntimeError("no recorded stage-query image left (what-if replay asked more often)")
        return image

    def look_again() -> Look:
        index = next(later, None)
        if index is None:
            raise RecordingError("no recorded look left (what-if replay looked again more often)")
        look, p = _look(rec, index)
        later_looks.append(p)
        return look

    first, p0 = _look(rec, 0)
    g2o = {int(k): v for k, v in p0["keypoints"]["geom_to_object"].items()}
    start = agent.start(meta["instruction"], first, rec.meta["objects"], g2o, stage_image=stage_image,
                        look_again=look_again, robot_base=_robot_base(rec))
    perception_identical = _same_keypoints(start.keypoints, p0["keypoints"])
    recorded_source = rec["programs"][0]["source"] if rec["programs"] else None
    program_identical = start.source == recorded_source
    program = agent.program

    per_chunk: list[dict[str, Any]] = []
    max_diff, controller_identical = 0.0, True
    for c in rec.chunks:
        obs = {k: np.asarray(v) for k, v in c["obs"].items()}
        d = agent.act(obs, int(c["index"]), int(c["seed"]))
        recorded = np.asarray(c["chunk"], np.float64)
        diff = _max_abs(d.chunk, recorded)
        max_diff = max(max_diff, diff)
        controller_identical &= (d.stage == int(c["stage"]) and _same_guidance(d, c)
                                 and d.hold == float(c.get("grasp_hold", 0.0))
                                 and (d.hold == 0.0 or d.hold_goal == c.get("grasp_goal", "closed")))
        row = {"index": int(c["index"]), "step": int(c["step"]), "max_abs_action_diff": diff,
               "stage": d.stage, "recorded_stage": int(c["stage"]), "lam": d.lam,
               "recorded_lam": float(c["lam"]), "ms": d.ms}
        if program is not None:  # both chunks under the recorded stage's program
            s_rec = int(c["score_stage"]) or program.num_stages
            with torch.no_grad():
                both = torch.as_tensor(np.stack([recorded, d.chunk]), dtype=torch.float32, device=cfg.device)
                r = program.reward(s_rec, agent.kp_t, agent.adapter(both)).detach().cpu().numpy()
            row.update(recorded_reward=float(r[0]), new_reward=float(r[1]), ee_diff_m=float(np.max(
                np.linalg.norm(np.asarray(c["selected_traj"]) - d.traj, axis=-1))))
        per_chunk.append(row)
        seen = agent.observe(d, float(c["gripper_after"]), ee=c.get("ee_after"))
        if seen.keypoints is not None:
            perception_identical &= _same_keypoints(seen.keypoints, later_looks[-1]["keypoints"])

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

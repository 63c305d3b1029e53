"""The closed-loop episode runner (``vls run``): a world, the one agent, recordings and videos.

One episode::

    world (task, perturbation, seed; targets read from the instruction by the world's task)
        ──▶ agent.start: perception of the first look (front and wrist cameras fused), VLM
            reward programs through the sandbox (on failure: unsteered, and said so)
        ──▶ per chunk c: agent.act(obs) with sampler seed chunk_seed(seed, c) ──▶ execute the
            first n actions in the world ──▶ agent.observe: adaptive guidance, Schmitt trigger,
            VLM stage queries, a new look when a retried grasp starts
        ──▶ until the world says the outcome is decided or the step limit

The runner owns only the world side: stepping, rendering the looks the agent asks for, the
recording (``vls.recording``: everything that decided an action, so ``vls replay`` re-runs the
same agent offline and checks every chunk), the video and the summary. Heavy parts (policy, VLM
client with its sandbox workers) are built once per process and reused (``parts_for``).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vls.agent import ChunkDecision, Look, SteeredAgent
from vls.config import save_config, to_dict
from vls.run_config import RunConfig, chunk_seed

logger = logging.getLogger(__name__)

SUMMARY_KEYS = ("seed", "success", "steps", "vlm_queries", "stages", "outcome", "chunk_ms_median", "error")


@dataclass
class Parts:
    """What is expensive to build and the same for every episode of a run."""

    policy: Any
    vlm: Any  # rewards.vlm.VLMClient
    device: str


_PARTS: dict[str, Parts] = {}


def parts_for(cfg: RunConfig) -> Parts:
    """Policy and VLM client for ``cfg``, built once per process and cached."""
    # the sandbox costs programs at the steering batch, so a run with another batch gets its own pool
    key = json.dumps([cfg.checkpoint, cfg.device, to_dict(cfg.vlm), to_dict(cfg.sandbox),
                      cfg.steering.batch_size], sort_keys=True)
    if key not in _PARTS:
        import torch

        from rewards.pool import SandboxConfig, WorkerPool
        from rewards.vlm import make_vlm
        from vls.policies import load_policy

        torch.set_num_threads(cfg.threads)
        vlm = make_vlm(cfg.vlm)
        # programs are costed at the batch they will be called with: the run's particle count
        sandbox = dataclasses.replace(cfg.sandbox, deployment_batch=cfg.steering.batch_size)
        if sandbox != SandboxConfig():  # the process-wide pool serves the defaults
            vlm.pool = WorkerPool(sandbox)
        _PARTS[key] = Parts(policy=load_policy(cfg.checkpoint, cfg.device), vlm=vlm, device=cfg.device)
    return _PARTS[key]


def world_options(cfg: RunConfig) -> dict[str, Any]:
    """The factory options of the task's world: ``config=`` the run config's section named
    after the world (``tabletop``) when it has one, else none."""
    from sim import world_for

    section = getattr(cfg, world_for(cfg.task).name, None)
    return {} if section is None else {"config": section}


def open_world(cfg: RunConfig, seed: int):
    """The reset world of episode ``seed`` of ``cfg`` (task, perturbation, instruction, targets
    and the world's own options)."""
    from sim import make_world

    return make_world(cfg.task, cfg.perturbation, seed, instruction=cfg.instruction,
                      targets=cfg.targets or None, **world_options(cfg))


def with_world_workspace(cfg: RunConfig, world) -> RunConfig:
    """``cfg`` with perception's workspace box set to the world's where it is None (the
    default); resolved before the episode is recorded, so replay keeps it."""
    from perception.pipeline import with_workspace

    return dataclasses.replace(cfg, perception=with_workspace(cfg.perception, world.workspace_bounds))


def look_at(world, cfg: RunConfig) -> Look:
    """Render the perception cameras of ``world`` now."""
    from perception.pipeline import render_views

    return Look(*render_views(world, cfg.perception))


def error_record(seed: int, error: str, tb: str | None = None) -> dict[str, Any]:
    """Record of an episode that crashed: a failure, with the error kept."""
    rec = {"seed": seed, "success": False, "steps": 0, "vlm_queries": 0, "stages": [], "outcome": {},
           "chunk_ms_median": None, "error": error, "steered": False}
    if tb:
        rec["traceback"] = tb
    return rec


@dataclass
class EpisodeResult:
    """One finished episode: its summary record, the recorder and the video frames."""

    record: dict[str, Any]
    recorder: Any
    video: Any
    annotated: np.ndarray | None
    transcript: list[dict[str, Any]]


def run_episode(cfg: RunConfig, seed: int, parts: Parts | None = None) -> EpisodeResult:
    """Run one closed-loop episode with scene and sampler seeds from ``seed``.

    ``result.record`` is the episode's row of summary.json: ``seed``, ``success``, ``steps``
    (control steps executed), ``vlm_queries`` (every request sent to the VLM: reward generation
    with its repairs, plus stage queries), ``stages`` (the stage of each chunk with repeats
    collapsed, 0 = every stage done; empty when unsteered), ``outcome`` (``world.outcome()``),
    ``chunk_ms_median`` (sampling time per chunk, 0.1 ms), ``error`` (None here), and
    ``steered``, ``unsteered`` (the method wanted reward programs and got none: it ran
    unsteered), ``chunks`` (executed), ``wait_share`` (``_Waits``: the share of control steps
    the robot would have waited for chunks), ``instruction``, ``targets``, ``notes`` (e.g. why it
    ran unsteered).
    """
    import torch

    from vls.recording import EpisodeRecorder

    parts = parts or parts_for(cfg)
    torch.set_num_threads(cfg.threads)
    world = open_world(cfg, seed)
    try:
        return _drive(cfg, seed, parts, world, EpisodeRecorder)
    finally:
        world.close()


def _drive(cfg: RunConfig, seed: int, parts: Parts, world, recorder_cls) -> EpisodeResult:
    cfg = with_world_workspace(cfg, world)
    agent = SteeredAgent(cfg, parts.policy, parts.vlm, world.action_space, device=parts.device)
    instruction = cfg.instruction or world.task.instruction
    max_steps = cfg.max_steps or world.task.horizon
    rec = recorder_cls({
        "config": to_dict(cfg), "seed": int(seed), "task": cfg.task, "instruction": instruction,
        "method": cfg.method, "perturbation": cfg.perturbation, "targets": dict(world.task.targets),
        "checkpoint": cfg.checkpoint, "policy_kind": parts.policy.kind, "horizon": int(parts.policy.horizon),
        "action_steps": int(agent.n_exec), "max_steps": int(max_steps), "threads": cfg.threads,
        "steering": to_dict(agent.steer_cfg), "controller": to_dict(agent.ctrl_cfg),
        "objects": dict(world.objects), "action_space": world.action_space.kind,
        "robot_base": {"position": list(world.robot_base.position), "yaw": world.robot_base.yaw},
    })
    video = _Video(cfg, world) if cfg.video.enabled else None
    step = 0

    def stage_image() -> np.ndarray:
        p = cfg.perception
        return world.render(camera=agent.kp.camera, width=p.width, height=p.height, modalities=("rgb",))["rgb"]

    first = look_at(world, cfg)
    start = agent.start(instruction, first, dict(world.objects), dict(world.geom_to_object),
                        stage_image=stage_image, look_again=lambda: look_at(world, cfg),
                        robot_base=world.robot_base)
    _record_look(rec, 0, first, start.keypoints, world)
    if start.source is not None:
        rec.programs.append({"source": start.source, "stages": start.stages, "attempts": start.attempts,
                             "num_stages": int(agent.program.num_stages)})
    notes = list(start.notes)

    obs = world.observation()
    chunk_i, chunk_ms, stages_seen = 0, [], []
    n, overlap = agent.n_exec, agent.overlap
    waits = _Waits(world.control_dt, overlap)

    def observe(d: ChunkDecision) -> None:
        gripper = world.gripper_opening(obs)
        rec.chunks[-1]["gripper_after"] = gripper
        rec.chunks[-1]["ee_after"] = np.asarray(obs["ee_pos"], np.float64)
        seen = agent.observe(d, gripper, ee=rec.chunks[-1]["ee_after"])
        if seen.look is not None:
            _record_look(rec, step, seen.look, seen.keypoints, world)
        if seen.event is not None:
            rec.add_stage_event({"chunk": d.index, "step": step, **seen.event})

    def decide(index: int) -> ChunkDecision:
        d = agent.act(obs, index, chunk_seed(seed, index))
        chunk_ms.append(d.ms)
        waits.add(d)
        if agent.controller:
            stages_seen.append(d.stage)
        rec.add_chunk(_chunk_record(d, obs, step, agent.steered))
        return d

    d = decide(0) if max_steps > 0 and not world.decided() else None
    while d is not None:
        nxt = None
        for j, action in enumerate(d.chunk[d.start:d.start + n]):
            if overlap and j == n - overlap:  # the next chunk is computed while these execute
                observe(d)
                nxt = decide(chunk_i + 1)
            a = agent.action_to_send(d, action, world.last_sent())
            if video is not None:
                video.frame(agent, d, step)
            rec.add_step(obs, a, world.physics_state())
            obs = world.step(a)
            step += 1
            if step >= max_steps or world.decided():
                break
        ended = step >= max_steps or world.decided()
        if nxt is None:
            observe(d)
            nxt = None if ended else decide(chunk_i + 1)
        elif ended:
            observe(nxt)  # decided while d executed and never executed itself: replay sees it too
        d = None if ended else nxt
        chunk_i += 1

    success = bool(world.success())
    outcome = world.outcome()
    transcript = agent.transcript()
    for ex in transcript:
        rec.add_vlm(ex)
    record = {
        "seed": int(seed), "success": success, "steps": int(step), "vlm_queries": len(transcript),
        "stages": [s for i, s in enumerate(stages_seen) if i == 0 or s != stages_seen[i - 1]],
        "outcome": outcome,
        "chunk_ms_median": round(statistics.median(chunk_ms), 1) if chunk_ms else None, "error": None,
        "steered": agent.steered, "unsteered": agent.want_program and agent.program is None,
        "chunks": chunk_i, "wait_share": waits.share(step), "instruction": instruction,
        "targets": dict(world.task.targets), "notes": notes,
    }
    rec.outcome = {**outcome, "success": success, "steps": int(step), "notes": notes,
                   "controller_trace": agent.controller.trace if agent.controller else []}
    if video is not None:
        video.last_frame(agent, success, outcome)
    return EpisodeResult(record=record, recorder=rec, video=video and video.video,
                         annotated=start.annotated, transcript=transcript)


class _Waits:
    """Control steps the robot would stand still waiting for chunks, at the measured chunk
    times: a chunk computed after the previous one executed keeps the robot waiting for all of
    its compute time; one computed while the previous one's last ``overlap`` actions execute
    only for what exceeds them. The first chunk (computed before the episode starts) is not
    counted."""

    def __init__(self, control_dt: float, overlap: int) -> None:
        self.dt, self.overlap, self.steps = float(control_dt), int(overlap), 0

    def add(self, d: ChunkDecision) -> None:
        if d.index == 0:
            return
        needed = math.ceil(d.ms / 1000.0 / self.dt)
        self.steps += max(0, needed - (self.overlap if d.start else 0))

    def share(self, executed: int) -> float:
        """Waiting steps over all steps (waiting + executed)."""
        total = self.steps + executed
        return round(self.steps / total, 4) if total else 0.0


def _chunk_record(d: ChunkDecision, obs: dict, step: int, steered: bool) -> dict[str, Any]:
    res = d.result

    def np_(t):
        return t.detach().cpu().numpy()

    return {
        "index": d.index, "step": step, "seed": d.seed, "stage": d.stage, "score_stage": d.score_stage,
        "lam": d.lam, "guidance_weight": d.guidance_weight, "grasp_hold": d.hold, "grasp_goal": d.hold_goal,
        "steered": steered, "obs": {k: np.asarray(v) for k, v in obs.items()},
        "chunk": d.chunk, "particles": np_(res.particles), "best_index": int(res.best_index),
        "rewards": np_(res.rewards), "weights": np_(res.weights),
        "traj": None if res.traj is None else np_(res.traj), "selected_traj": d.traj,
        "reward": float(res.reward) if steered else None, "trace": {k: np_(v) for k, v in res.trace.items()},
        "warnings": list(res.warnings), "ms": d.ms,
    }


def _record_look(rec, step: int, look: Look, kp, world) -> None:
    """Store one look (the frames, their cameras, the keypoints perceived from them) for replay."""
    cams = {n: {"name": n, "K": np.asarray(c.K, np.float64), "T_world_cam": np.asarray(c.T_world_cam, np.float64),
                "width": int(c.width), "height": int(c.height)} for n, c in look.cameras.items()}
    rec.add_perception(step, {n: dict(f) for n, f in look.frames.items()}, cams, {
        "xyz": np.asarray(kp.xyz, np.float64), "labels": list(kp.labels), "pixels": np.asarray(kp.pixels),
        "objects": dict(kp.objects), "camera": kp.camera,
        "geom_to_object": {str(k): v for k, v in world.geom_to_object.items()},
    })


class _Video:
    """The episode's MP4 frames: the video camera with keypoints, the chosen EE trajectory and
    one line of state drawn on."""

    def __init__(self, cfg: RunConfig, world) -> None:
        from vls.video import EpisodeVideo

        self.cfg, self.world = cfg, world
        self.video = EpisodeVideo(cfg.video.fps)

    def _add(self, agent: SteeredAgent, lines: list[str], trajectory=None) -> None:
        from vls.video import draw_overlay

        v = self.cfg.video
        rgb = self.world.render(camera=v.camera, width=v.width, height=v.height, modalities=("rgb",))["rgb"]
        cam = self.world.camera(v.camera, v.width, v.height)
        self.video.add(draw_overlay(rgb, cam.K, cam.T_world_cam, keypoints=agent.kp_t.cpu().numpy(),
                                    trajectory=trajectory, lines=lines, scale=v.scale))

    def frame(self, agent: SteeredAgent, d: ChunkDecision, step: int) -> None:
        stage = f"stage {d.stage}/{agent.program.num_stages}" if agent.steered else "unsteered"
        self._add(agent, [f"{self.cfg.method} | {stage} | lambda {d.lam:.1f}", f"step {step} chunk {d.index}"],
                  trajectory=d.traj)

    def last_frame(self, agent: SteeredAgent, success: bool, outcome: dict) -> None:
        facts = ", ".join(f"{k} {v if v is not None else '-'}" for k, v in outcome.items())
        self._add(agent, [f"{self.cfg.method} | {'success' if success else 'failure'}", facts])


def save_episode(result: EpisodeResult, folder: str | Path, *, record: bool = True) -> dict[str, Path]:
    """Write an episode's files: recording.h5, video.mp4, keypoints.png, transcript.json, episode.json."""
    from perception.annotate import save_png
    from rewards.vlm import Transcript

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    if record:
        result.recorder.save(folder / "recording.h5")
        paths["recording"] = folder / "recording.h5"
    if result.video is not None:
        p = result.video.save(folder / "video.mp4")
        if p is not None:
            paths["video"] = p
    if result.annotated is not None:
        paths["keypoints"] = save_png(result.annotated, folder / "keypoints.png")
    paths["transcript"] = Transcript.from_dicts(result.transcript).save(folder / "transcript.json")
    programs = result.recorder.programs
    (folder / "episode.json").write_text(json.dumps({**result.record, "programs": programs}, indent=2, default=str))
    paths["episode"] = folder / "episode.json"
    return paths


def summarize(cfg: RunConfig, records: list[dict[str, Any]]) -> dict[str, Any]:
    """summary.json: success rate, counts, per-episode rows and the resolved config. Episodes
    whose method wanted reward programs and ran unsteered (reward generation failed) are counted."""
    n = len(records)
    unsteered = sum(1 for r in records if r.get("unsteered"))
    return {"success_rate": sum(r["success"] for r in records) / n if n else 0.0, "n_episodes": n,
            "method": cfg.method, "unsteered": unsteered, "episodes": records, "config": to_dict(cfg)}


def run_episodes(cfg: RunConfig, out_dir: str | Path | None, *, progress: bool = True) -> dict[str, Any]:
    """Episodes ``seed .. seed + episodes - 1``; writes summary.json, config.yaml, episodes/NNNN/.

    An episode that raises is recorded with its error and the run goes on. On Ctrl-C the
    summary of the episodes finished so far is written before ``KeyboardInterrupt`` goes up.
    """
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        save_config(cfg, out / "config.yaml")
    parts = parts_for(cfg)
    records: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.episodes, desc=f"{cfg.method} {cfg.task}", unit="ep", dynamic_ncols=True)
    try:
        for i, seed in enumerate(range(cfg.seed, cfg.seed + cfg.episodes)):
            t0 = time.perf_counter()
            try:
                result = run_episode(cfg, seed, parts)
                rec = result.record
                if out is not None:
                    save_episode(result, out / "episodes" / f"{i:04d}", record=cfg.record)
            except Exception as exc:  # noqa: BLE001 - one broken episode must not end the run
                logger.exception("episode with seed %d crashed", seed)
                rec = error_record(seed, f"{type(exc).__name__}: {exc}")
            rec["wall_s"] = round(time.perf_counter() - t0, 2)
            records.append(rec)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(success=f"{sum(r['success'] for r in records)}/{len(records)}")
    finally:
        if bar is not None:
            bar.close()
        summary = summarize(cfg, records)
        if out is not None:
            (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    return summary


def format_summary(summary: dict[str, Any]) -> str:
    """A small results table for the end of ``vls run``."""
    rows = ["| episode | seed | success | steps | outcome | VLM queries | chunk ms | waited | note |",
            "|---|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(summary["episodes"]):
        ms = r.get("chunk_ms_median")
        note = r.get("error") or "; ".join(r.get("notes") or []) or ""
        outcome = ", ".join(f"{k}: {v}" for k, v in (r.get("outcome") or {}).items())
        wait = r.get("wait_share")
        rows.append(f"| {i} | {r['seed']} | {'yes' if r['success'] else 'no'} | {r['steps']} | {outcome} | "
                    f"{r['vlm_queries']} | {'–' if ms is None else f'{ms:.0f}'} | "
                    f"{'–' if wait is None else f'{wait:.0%}'} | {note[:80]} |")
    n, k = summary["n_episodes"], sum(r["success"] for r in summary["episodes"])
    rows.append(f"\nsuccess {k}/{n} = {100 * summary['success_rate']:.0f}% ({summary['method']})")
    if summary.get("unsteered"):
        rows.append(f"WARNING: {summary['unsteered']}/{n} episodes ran UNSTEERED (reward generation failed; "
                    f"see the notes column)")
    return "\n".join(rows)


__all__ = ["EpisodeResult", "Parts", "error_record", "format_summary", "parts_for", "run_episode",
           "run_episodes", "save_episode", "summarize"]

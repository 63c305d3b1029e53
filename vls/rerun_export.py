"""Export a recorded episode to a Rerun ``.rrd`` file to scrub through it in the Rerun viewer.

Timeline ``step`` (control steps). Entities:

- ``world/points/<camera>``: the camera's depth back-projected to coloured world points, at every
  perception call; ``world/cameras/<camera>``: its pose, pinhole and RGB image;
- ``world/keypoints``: the keypoints with their index and object label;
- ``world/particles``: every particle's EE trajectory of each chunk; ``world/selected``: the
  chosen one; ``world/ee``: the executed end-effector path;
- ``reward/chosen``, ``reward/particles_mean``, ``reward/particles_max``, ``controller/lambda``,
  ``controller/stage``, ``sampler/ess_final``: scalars over time; ``events``: stage decisions.

Rerun is optional (``pip install 'vls[rerun]'``) and imported only here.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from vls.recording import read_recording

logger = logging.getLogger(__name__)

MAX_POINTS = 20000  # per camera frame


def require_rerun():
    try:
        import rerun as rr
    except ImportError as exc:
        raise RuntimeError("the Rerun export needs rerun-sdk: pip install 'vls[rerun]' "
                           "(or pip install rerun-sdk)") from exc
    return rr


def depth_points(rgb: np.ndarray, depth: np.ndarray, K: np.ndarray, T_world_cam: np.ndarray,
                 max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """Back-project ``depth (H, W)`` [m, 0 = nothing] -> world points ``(N, 3)`` and colours ``(N, 3)``.

    A regular pixel stride keeps at most ``max_points``, deterministically.
    """
    v, u = np.nonzero(np.isfinite(depth) & (depth > 0))
    stride = max(1, int(np.ceil(len(v) / max_points)))
    v, u = v[::stride], u[::stride]
    z = depth[v, u].astype(np.float64)
    cam = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], axis=1)
    pts = cam @ T_world_cam[:3, :3].T + T_world_cam[:3, 3]
    return pts, rgb[v, u]


def export_rerun(recording: str | Path, out: str | Path) -> Path:
    """Write the episode at ``recording`` (folder or .h5) to ``out`` (.rrd); returns ``out``."""
    rr = require_rerun()
    rec = read_recording(recording)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stream = rr.RecordingStream("vls_episode", recording_id=rec.checksum[:32])
    stream.save(out)
    meta = rec.meta
    stream.log("episode", rr.TextDocument(
        f"task {meta.get('task')}, instruction {meta.get('instruction')!r}, method {meta.get('method')}, "
        f"seed {meta.get('seed')}, outcome {rec['outcome']}"), static=True)

    for p in rec.perception:
        stream.set_time("step", sequence=int(p["step"]))
        for name, frame in p["frames"].items():
            cam = p["camera"][name]
            K, T = np.asarray(cam["K"]), np.asarray(cam["T_world_cam"])
            pts, colors = depth_points(frame["rgb"], frame["depth"], K, T)
            stream.log(f"world/points/{name}", rr.Points3D(pts, colors=colors, radii=0.002))
            stream.log(f"world/cameras/{name}", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))
            stream.log(f"world/cameras/{name}", rr.Pinhole(image_from_camera=K, width=int(cam["width"]),
                                                           height=int(cam["height"]), camera_xyz=rr.ViewCoordinates.RDF))
            stream.log(f"world/cameras/{name}/rgb", rr.Image(frame["rgb"]))
        kp = p["keypoints"]
        labels = [f"{i}: {label}" for i, label in enumerate(kp["labels"])]
        stream.log("world/keypoints", rr.Points3D(np.asarray(kp["xyz"]), labels=labels, radii=0.008,
                                                  colors=[255, 255, 255]))

    for c in rec.chunks:
        stream.set_time("step", sequence=int(c["step"]))
        if c.get("traj") is not None:
            stream.log("world/particles", rr.LineStrips3D(list(np.asarray(c["traj"])), radii=0.0015,
                                                         colors=[120, 160, 255]))
        stream.log("world/selected", rr.LineStrips3D([np.asarray(c["selected_traj"])], radii=0.004,
                                                     colors=[255, 140, 0]))
        if c.get("reward") is not None and np.isfinite(c["reward"]):
            stream.log("reward/chosen", rr.Scalars(float(c["reward"])))
        r = np.asarray(c["rewards"], np.float64)
        if np.isfinite(r).any():
            stream.log("reward/particles_mean", rr.Scalars(float(np.nanmean(r))))
            stream.log("reward/particles_max", rr.Scalars(float(np.nanmax(r))))
        stream.log("controller/lambda", rr.Scalars(float(c["lam"])))
        stream.log("controller/stage", rr.Scalars(float(c["stage"])))
        ess = np.asarray(c["trace"].get("ess", []), np.float64)
        if ess.size:
            stream.log("sampler/ess_final", rr.Scalars(float(ess[-1])))

    ee = np.asarray(rec["steps"]["obs"].get("ee_pos", np.zeros((0, 3))))
    for i in range(len(ee)):
        stream.set_time("step", sequence=i)
        stream.log("world/ee", rr.LineStrips3D([ee[: i + 1]], radii=0.003, colors=[80, 220, 120]))
    for e in rec["stage_events"]:
        stream.set_time("step", sequence=int(e["step"]))
        stream.log("events", rr.TextLog(f"chunk {e['chunk']}: {e.get('decision')} -> stage {e.get('next_stage')}"))
    stream.flush()
    stream.disconnect()
    logger.info("wrote %s", out)
    return out


"""Self-describing HDF5 recordings of one episode, written atomically and checked on read.

A recording holds everything needed to re-run an episode's decisions without the simulator
(``vls replay``): camera frames and camera parameters at every perception call, the robot state
and observation at every control step, the executed actions, per-chunk sampler seeds, particles
and traces, the VLM exchanges, the reward programs, the stage events and the outcome.

File layout (``FORMAT = "vls-episode"``, ``FORMAT_VERSION``)::

    /                        attrs: format, format_version, vls_version, created, sha256, manifest
    /meta                    config (JSON), task, instruction, method, seed, robot_base
                             {position [x, y, z] m, yaw rad} (absent in older recordings), ...
    /perception/00000/       rgb (H,W,3) uint8, depth (H,W) float32 m, seg (H,W) int32,
                             K (3,3), T_world_cam (4,4), keypoints (K,3), labels, pixels, step
    /steps/                  obs/<key> (N, ...), action (N, D), qpos (N, nq), qvel (N, nv)
    /chunks/00000/           seed, step, stage, lam, obs/<key>, chunk (T,D), particles (B,T,D),
                             particles_ee (B,T,3), rewards (B,), best_index, trace/<name>
    /vlm, /programs, /stage_events, /outcome   JSON documents

The tree is generic: a ``dict`` becomes a group, a list holding arrays or dicts becomes a group
of ``00000``-numbered children, a numpy array becomes a dataset, and anything else is stored as
a JSON string dataset. Every dataset carries the sha256 of its path, dtype, shape and bytes; the
root holds the manifest of all digests and the sha256 of that manifest, so a flipped byte, a
dropped or an added dataset is reported by name. The file is written to a temporary name in the
same folder and renamed, so a crash never leaves a half file under the final name.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

FORMAT = "vls-episode"
FORMAT_VERSION = 1
_KIND = "vls_kind"  # attribute on groups/datasets: "dict", "list", "array", "json"
_COMPRESS_BYTES = 4096  # arrays above this size are gzip-compressed


class RecordingError(ValueError):
    """A recording that cannot be used: missing, truncated, corrupt, or of another format."""


# ---------------------------------------------------------------------------------------- encode


def _to_numpy(value: Any) -> np.ndarray | None:
    if isinstance(value, np.ndarray):
        return value
    if isinstance(value, np.generic):
        return np.asarray(value)
    if type(value).__module__.startswith("torch") and hasattr(value, "detach"):
        return value.detach().cpu().numpy()
    return None


def _is_tree(value: Any) -> bool:
    """True when ``value`` (a list) holds arrays or dicts and so becomes a group, not JSON."""
    return any(
        _to_numpy(v) is not None or isinstance(v, dict) or (isinstance(v, (list, tuple)) and _is_tree(v))
        for v in value
    )


def _digest(path: str, data: np.ndarray | bytes, dtype: str, shape: tuple) -> str:
    h = hashlib.sha256()
    h.update(path.encode())
    h.update(dtype.encode())
    h.update(repr(tuple(int(s) for s in shape)).encode())
    h.update(data if isinstance(data, bytes) else np.ascontiguousarray(data).tobytes())
    return h.hexdigest()


def _json_default(value: Any) -> Any:
    arr = _to_numpy(value)
    if arr is not None:
        return arr.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__} in a recording")


def _write(group: h5py.Group, name: str, value: Any, path: str, manifest: dict[str, str]) -> None:
    if "/" in name or not name:
        raise ValueError(f"recording key {name!r} at {path!r} must be a non-empty name without '/'")
    here = f"{path}/{name}"
    arr = _to_numpy(value)
    if isinstance(value, dict):
        sub = group.create_group(name)
        sub.attrs[_KIND] = "dict"
        sub.attrs["keys"] = json.dumps([str(k) for k in value])  # HDF5 lists names sorted
        for key, item in value.items():
            _write(sub, str(key), item, here, manifest)
    elif isinstance(value, (list, tuple)) and _is_tree(value):
        sub = group.create_group(name)
        sub.attrs[_KIND] = "list"
        for i, item in enumerate(value):
            _write(sub, f"{i:05d}", item, here, manifest)
    elif arr is not None:
        if arr.dtype == object or arr.dtype.kind in "USV":
            raise ValueError(f"recording array {here!r} has dtype {arr.dtype}; store text as str")
        kwargs = {"compression": "gzip", "compression_opts": 4} if arr.nbytes > _COMPRESS_BYTES else {}
        ds = group.create_dataset(name, data=arr, **kwargs)
        ds.attrs[_KIND] = "array"
        ds.attrs["sha256"] = manifest[here] = _digest(here, arr, arr.dtype.str, arr.shape)
    else:
        text = json.dumps(value, default=_json_default, allow_nan=True)
        ds = group.create_dataset(name, data=text, dtype=h5py.string_dtype("utf-8"))
        ds.attrs[_KIND] = "json"
        ds.attrs["sha256"] = manifest[here] = _digest(here, text.encode(), "json", ())


def _manifest_digest(manifest: dict[str, str]) -> str:
    lines = "\n".join(f"{k} {manifest[k]}" for k in sorted(manifest))
    return hashlib.sha256(lines.encode()).hexdigest()


def write_recording(path: str | Path, data: dict[str, Any]) -> str:
    """Write ``data`` (nested dicts/lists of arrays and JSON values) to ``path`` atomically.

    Returns the sha256 of the manifest (the recording's checksum).
    """
    from vls import __version__

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}"
    manifest: dict[str, str] = {}
    try:
        with h5py.File(tmp, "w") as f:
            for key, value in data.items():
                _write(f, str(key), value, "", manifest)
            checksum = _manifest_digest(manifest)
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["vls_version"] = __version__
            f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
            f.attrs["manifest"] = json.dumps(manifest, sort_keys=True)
            f.attrs["sha256"] = checksum
            f.flush()
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return checksum


# ---------------------------------------------------------------------------------------- decode


def _read(node: h5py.Group | h5py.Dataset, path: str, verify: bool, seen: dict[str, str]) -> Any:
    kind = node.attrs.get(_KIND)
    if isinstance(node, h5py.Group):
        names = sorted(node)
        if kind == "dict" and "keys" in node.attrs:
            order = json.loads(node.attrs["keys"])
            names = [n for n in order if n in node] + [n for n in names if n not in order]
        items = {name: _read(node[name], f"{path}/{name}", verify, seen) for name in names}
        return list(items.values()) if kind == "list" else items
    if kind == "json":
        raw = node[()]
        text = raw.decode() if isinstance(raw, bytes) else str(raw)
        digest = _digest(path, text.encode(), "json", ())
        value: Any = None
        if not verify or digest == node.attrs.get("sha256"):
            value = json.loads(text)
    else:
        value = node[()]
        arr = np.asarray(value)
        digest = _digest(path, arr, arr.dtype.str, arr.shape)
    seen[path] = digest
    if verify and digest != node.attrs.get("sha256"):
        raise RecordingError(
            f"dataset {path!r} fails its checksum (stored {str(node.attrs.get('sha256'))[:12]}…, "
            f"computed {digest[:12]}…): the recording is corrupt; re-run the episode to record it again"
        )
    return value


@dataclass
class Recording:
    """A recording read back: the data tree plus its header.

    ``data`` has the top-level keys written by ``EpisodeRecorder.to_dict`` (``meta``,
    ``perception``, ``steps``, ``chunks``, ``vlm``, ``programs``, ``stage_events``, ``outcome``).
    """

    path: Path
    format_version: int
    checksum: str
    data: dict[str, Any] = field(repr=False)

    def __getitem__(self, key: str) -> Any:
        if key not in self.data:
            raise RecordingError(f"recording {self.path} has no {key!r} section; it holds {sorted(self.data)}")
        return self.data[key]

    @property
    def meta(self) -> dict[str, Any]:
        return self["meta"]

    @property
    def chunks(self) -> list[dict[str, Any]]:
        return self.data.get("chunks", [])

    @property
    def perception(self) -> list[dict[str, Any]]:
        return self.data.get("perception", [])


def read_recording(path: str | Path, *, verify: bool = True) -> Recording:
    """Read and (by default) verify a recording; any problem raises ``RecordingError`` that names it."""
    path = Path(path)
    if path.is_dir():
        path = path / "recording.h5"
    if not path.exists():
        raise RecordingError(f"no recording at {path}; pass an episode folder holding recording.h5")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        size = path.stat().st_size
        raise RecordingError(
            f"recording {path} ({size} bytes) cannot be opened as HDF5 — it is truncated or not a "
            f"recording ({exc}); re-run the episode to record it again"
        ) from exc
    with f:
        fmt = f.attrs.get("format")
        if fmt != FORMAT:
            raise RecordingError(f"{path} is an HDF5 file but not a VLS episode recording (format={fmt!r})")
        version = int(f.attrs.get("format_version", -1))
        if version != FORMAT_VERSION:
            raise RecordingError(
                f"recording {path} has format version {version}; this vls reads version "
                f"{FORMAT_VERSION}: re-record it with this version"
            )
        try:
            manifest = json.loads(f.attrs["manifest"])
            checksum = str(f.attrs["sha256"])
        except (KeyError, ValueError) as exc:
            raise RecordingError(f"recording {path} lacks its manifest/checksum header ({exc})") from exc
        if verify and _manifest_digest(manifest) != checksum:
            raise RecordingError(f"recording {path}: the manifest does not match the stored checksum (header corrupt)")
        seen: dict[str, str] = {}
        try:
            data = {name: _read(f[name], f"/{name}", verify, seen) for name in sorted(f)}
        except RecordingError:
            raise
        except (OSError, KeyError, ValueError, RuntimeError) as exc:
            raise RecordingError(
                f"recording {path} is damaged: reading failed with {type(exc).__name__}: {exc}; "
                "re-run the episode to record it again"
            ) from exc
    if verify:
        missing = sorted(set(manifest) - set(seen))
        extra = sorted(set(seen) - set(manifest))
        if missing:
            raise RecordingError(f"recording {path} is missing dataset(s) {missing[:5]} listed in its manifest")
        if extra:
            raise RecordingError(f"recording {path} holds dataset(s) {extra[:5]} not in its manifest")
    return Recording(path=path, format_version=version, checksum=checksum, data=data)


# -------------------------------------------------------------------------------------- recorder


def _stack(rows: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    if not rows:
        return {}
    return {key: np.stack([np.asarray(r[key]) for r in rows]) for key in rows[0]}


class EpisodeRecorder:
    """Collects one episode as it runs; ``save(path)`` writes it with ``write_recording``."""

    def __init__(self, meta: dict[str, Any]) -> None:
        self.meta = dict(meta)
        self.perception: list[dict[str, Any]] = []
        self._obs: list[dict[str, Any]] = []
        self._actions: list[np.ndarray] = []
        self._state: list[dict[str, Any]] = []
        self.chunks: list[dict[str, Any]] = []
        self.vlm: list[dict[str, Any]] = []
        self.programs: list[dict[str, Any]] = []
        self.stage_events: list[dict[str, Any]] = []
        self.outcome: dict[str, Any] = {}

    def add_perception(self, step: int, frames: dict[str, np.ndarray], camera: dict[str, Any],
                       keypoints: dict[str, Any]) -> None:
        """``frames``: rgb/depth/seg; ``camera``: K (3,3), T_world_cam (4,4), width, height, name;
        ``keypoints``: xyz (K,3), labels, pixels (K,2), objects."""
        self.perception.append({"step": int(step), "frames": dict(frames), "camera": dict(camera),
                                "keypoints": dict(keypoints)})

    def add_step(self, obs: dict[str, np.ndarray], action: np.ndarray, state: dict[str, Any]) -> None:
        """One control step: the observation the action was chosen from, the action, the sim state."""
        self._obs.append({k: np.asarray(v) for k, v in obs.items()})
        self._actions.append(np.asarray(action, dtype=np.float64))
        self._state.append({k: np.asarray(v, dtype=np.float64) for k, v in state.items()})

    def add_chunk(self, record: dict[str, Any]) -> None:
        self.chunks.append(record)

    def add_vlm(self, exchange: dict[str, Any]) -> None:
        self.vlm.append(exchange)

    def add_stage_event(self, event: dict[str, Any]) -> None:
        self.stage_events.append(event)

    @property
    def num_steps(self) -> int:
        return len(self._actions)

    def to_dict(self) -> dict[str, Any]:
        steps: dict[str, Any] = {"obs": _stack(self._obs), **_stack(self._state)}
        if self._actions:
            steps["action"] = np.stack(self._actions)
        return {
            "meta": self.meta, "perception": self.perception, "steps": steps, "chunks": self.chunks,
            "vlm": self.vlm, "programs": self.programs, "stage_events": self.stage_events,
            "outcome": self.outcome,
        }

    def save(self, path: str | Path) -> str:
        return write_recording(path, self.to_dict())

"""Demonstration data -> training windows (observation at step i, actions i .. i+T-1).

Reads the robomimic-style layout that ``vls demos`` writes::

    data/demo_<i>/obs/{qpos (N,7), gripper (N,1), ee_pos (N,3), objects (N,6,4), object_mask (N,6)}
    data/demo_<i>/actions (N, 8)

Every step of every demo starts one window; windows that run past a demo's end repeat its last
action (the arm holds still), as Diffusion Policy pads its sequences.
"""

from __future__ import annotations

import hashlib
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import torch
from torch import Tensor

from vls.policies.config import OBS_KEYS, PolicyConfig

logger = logging.getLogger(__name__)


@dataclass
class DemoWindows:
    """All training windows of a demo file, as CPU tensors.

    obs: {key: (N, ...)}; actions: (N, T, D); demo_index: (N,) which demo each window is from.
    attrs: the file's ``data`` group attributes (env config etc.), JSON-safe.
    """

    obs: dict[str, Tensor]
    actions: Tensor
    demo_index: Tensor
    num_demos: int
    attrs: dict

    def __len__(self) -> int:
        return self.actions.shape[0]

    def batch(self, idx: Tensor) -> tuple[dict[str, Tensor], Tensor]:
        return {k: v[idx] for k, v in self.obs.items()}, self.actions[idx]


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _jsonable(value):
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def load_windows(path: str | Path, cfg: PolicyConfig, max_demos: int | None = None) -> DemoWindows:
    """Read ``path`` and cut every demo into windows of ``cfg.horizon`` actions.

    Raises ``FileNotFoundError`` / ``ValueError`` naming the file, demo and key that is wrong.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"demo file {path} does not exist; create it with `vls demos`")
    T = cfg.horizon
    expected = cfg.obs_shapes()
    obs_parts: dict[str, list[np.ndarray]] = {k: [] for k in OBS_KEYS}
    act_parts, index_parts = [], []
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"{path} is not a readable HDF5 file ({exc})") from exc
    with f:
        if "data" not in f:
            raise ValueError(f"{path} has no 'data' group; expected data/demo_<i>/{{obs,actions}}")
        attrs = {k: _jsonable(v) for k, v in f["data"].attrs.items()}
        names = sorted((n for n in f["data"] if n.startswith("demo_")), key=lambda n: int(n.split("_")[1]))
        if max_demos is not None:
            names = names[:max_demos]
        if not names:
            raise ValueError(f"{path} holds no demos under data/")
        for d, name in enumerate(names):
            g = f["data"][name]
            if "actions" not in g or "obs" not in g:
                raise ValueError(f"{path}: data/{name} needs 'actions' and 'obs'")
            actions = np.asarray(g["actions"], dtype=np.float32)
            n = actions.shape[0]
            if actions.ndim != 2 or actions.shape[1] != cfg.action_dim:
                raise ValueError(
                    f"{path}: data/{name}/actions has shape {actions.shape}, expected (N, {cfg.action_dim})"
                )
            if n == 0:
                logger.warning("%s: data/%s is empty, skipped", path, name)
                continue
            for key in OBS_KEYS:
                if key not in g["obs"]:
                    raise ValueError(f"{path}: data/{name}/obs lacks {key!r}")
                arr = np.asarray(g["obs"][key], dtype=np.float32)
                if arr.shape != (n, *expected[key]):
                    raise ValueError(
                        f"{path}: data/{name}/obs/{key} has shape {arr.shape}, expected "
                        f"({n}, {', '.join(map(str, expected[key]))}); the policy config does not "
                        "match this data"
                    )
                obs_parts[key].append(arr)
            pad = np.concatenate([actions, np.repeat(actions[-1:], T - 1, axis=0)], axis=0)
            idx = np.arange(n)[:, None] + np.arange(T)[None, :]
            act_parts.append(pad[idx])  # (n, T, D)
            index_parts.append(np.full(n, d, dtype=np.int64))
    if not act_parts:
        raise ValueError(f"{path}: every demo is empty")
    obs = {k: torch.from_numpy(np.concatenate(v)) for k, v in obs_parts.items()}
    windows = DemoWindows(
        obs=obs, actions=torch.from_numpy(np.concatenate(act_parts)),
        demo_index=torch.from_numpy(np.concatenate(index_parts)), num_demos=len(act_parts),
        attrs=json.loads(json.dumps(attrs, default=str)),
    )
    logger.info("loaded %d windows from %d demos in %s", len(windows), windows.num_demos, path)
    return windows

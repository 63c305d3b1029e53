"""Policy checkpoints: safetensors weights + JSON config + JSON provenance, never a pickle.

A checkpoint is a folder::

    config.json        {"format": "vls-policy", "version": 1, "policy": PolicyConfig as a dict}
    model.safetensors  every parameter and buffer, including the normalization statistics
                       (``normalizer.action_low`` ... ``normalizer.rel_std``)
    provenance.json    data sha256, training config, git commit, steps, seed, timings

``load_policy("diffusion_touch_cube")`` finds a bundled reference checkpoint under the
``checkpoints`` package; any other argument is a folder path. Loading checks that the weights
fit the config exactly and, when given an observation, that it fits the config's shapes.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
from collections.abc import Mapping
from pathlib import Path

import torch
from safetensors.torch import load_file, save_file

from vls.config import from_dict, to_dict
from vls.policies.config import PolicyConfig
from vls.policies.model import ChunkPolicy, make_policy

logger = logging.getLogger(__name__)

FORMAT = "vls-policy"
VERSION = 1
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
PROVENANCE_FILE = "provenance.json"


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message says which file and what is wrong."""


def git_commit(cwd: str | Path | None = None) -> str | None:
    """Current commit of the repository holding this package (None outside a git checkout)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd or Path(__file__).resolve().parent,
            capture_output=True, text=True, timeout=5, check=True,
        )
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # safetensors creates its files owner-only
    os.replace(tmp, path)


def save_checkpoint(
    policy: ChunkPolicy, out_dir: str | Path, provenance: Mapping | None = None,
    state_dict: Mapping[str, torch.Tensor] | None = None,
) -> Path:
    """Write ``policy`` (or ``state_dict`` for it, e.g. EMA weights) to ``out_dir``; returns it.

    Files are written to a temporary name first, so an interrupted save never leaves a truncated
    checkpoint behind.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().to("cpu").contiguous() for k, v in (state_dict or policy.state_dict()).items()}
    meta = {"format": FORMAT, "version": str(VERSION), "kind": policy.kind}
    _atomic_write(out / WEIGHTS_FILE, lambda p: save_file(tensors, str(p), metadata=meta))
    config = {"format": FORMAT, "version": VERSION, "policy": to_dict(policy.cfg)}
    _atomic_write(out / CONFIG_FILE, lambda p: p.write_text(json.dumps(config, indent=2) + "\n"))
    if provenance is not None:
        text = json.dumps(dict(provenance), indent=2, default=str) + "\n"
        _atomic_write(out / PROVENANCE_FILE, lambda p: p.write_text(text))
    return out


def resolve_checkpoint(path_or_name: str | Path) -> Path:
    """A folder path, or the name of a bundled checkpoint (``"flow_place_cube"``) -> its folder."""
    path = Path(path_or_name)
    if path.is_dir():
        return path
    if path.exists():
        raise CheckpointError(f"{path} is a file; a checkpoint is a folder holding {CONFIG_FILE} and {WEIGHTS_FILE}")
    name = str(path_or_name)
    if "/" not in name and os.sep not in name:
        from vls.resources import checkpoint_path

        return checkpoint_path(name)
    raise FileNotFoundError(f"checkpoint folder {path} does not exist")


def read_config(folder: str | Path) -> PolicyConfig:
    """``config.json`` of a checkpoint folder -> ``PolicyConfig`` (errors name the file)."""
    file = Path(folder) / CONFIG_FILE
    if not file.exists():
        raise CheckpointError(f"{file} is missing; the folder is not a policy checkpoint")
    try:
        data = json.loads(file.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{file} is corrupt or truncated (not valid JSON: {exc})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT or "policy" not in data:
        raise CheckpointError(f"{file} is not a {FORMAT} config (needs 'format' and 'policy' keys)")
    if data.get("version") != VERSION:
        raise CheckpointError(f"{file} has format version {data.get('version')}, this code reads {VERSION}")
    policy = dict(data["policy"])
    # configs written before object tokens existed describe a U-Net without them
    policy.setdefault("token_dim", 0)
    try:
        return from_dict(PolicyConfig, policy, where=f"{file}:policy")
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"{file} holds an invalid policy config: {exc}") from exc


def read_provenance(folder: str | Path) -> dict:
    file = Path(folder) / PROVENANCE_FILE
    if not file.exists():
        return {}
    try:
        return json.loads(file.read_text())
    except json.JSONDecodeError as exc:
        raise CheckpointError(f"{file} is corrupt or truncated (not valid JSON: {exc})") from exc


def load_state(folder: str | Path, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """``model.safetensors`` -> state dict; a damaged file raises ``CheckpointError`` naming it."""
    file = Path(folder) / WEIGHTS_FILE
    if not file.exists():
        raise CheckpointError(f"{file} is missing; the checkpoint has no weights")
    try:
        return load_file(str(file), device=str(device))
    except Exception as exc:  # safetensors raises its own error types for damaged headers/data
        raise CheckpointError(
            f"{file} is corrupt or truncated ({type(exc).__name__}: {exc}); re-copy or retrain it"
        ) from exc


def _load_weights(policy: ChunkPolicy, state: Mapping[str, torch.Tensor], where: Path) -> None:
    own = policy.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    wrong = [
        f"{k}: file {tuple(state[k].shape)} vs config {tuple(own[k].shape)}"
        for k in own if k in state and state[k].shape != own[k].shape
    ]
    if missing or unexpected or wrong:
        parts = []
        if missing:
            parts.append(f"missing tensors {missing[:5]}{' ...' if len(missing) > 5 else ''}")
        if unexpected:
            parts.append(f"unexpected tensors {unexpected[:5]}{' ...' if len(unexpected) > 5 else ''}")
        if wrong:
            parts.append(f"shape mismatches {wrong[:5]}{' ...' if len(wrong) > 5 else ''}")
        raise CheckpointError(f"weights in {where} do not match its {CONFIG_FILE}: " + "; ".join(parts))
    policy.load_state_dict(state, strict=True)


def check_compatible(policy: ChunkPolicy, obs: Mapping | None = None, action_dim: int | None = None) -> None:
    """Raise ``CheckpointError`` if the task's observation or action size differs from the policy's."""
    if action_dim is not None and action_dim != policy.action_dim:
        raise CheckpointError(
            f"the policy produces {policy.action_dim}-D actions but the task takes {action_dim}-D "
            "actions; use a checkpoint trained for this task"
        )
    if obs is not None:
        try:
            policy.check_obs(obs)
        except ValueError as exc:
            raise CheckpointError(f"checkpoint does not fit the task: {exc}") from exc


def load_policy(
    path_or_name: str | Path, device: str | torch.device = "cpu", *, obs: Mapping | None = None,
    action_dim: int | None = None,
) -> ChunkPolicy:
    """Load a frozen (eval mode, no parameter gradients) policy on ``device``.

    ``path_or_name``: a checkpoint folder or a bundled name (``"diffusion_touch_cube"``).
    ``obs`` / ``action_dim``: the task's observation dict and action size, checked against the
    checkpoint's config when given.
    """
    folder = resolve_checkpoint(path_or_name)
    cfg = read_config(folder)
    policy = make_policy(cfg, device)
    _load_weights(policy, load_state(folder, device), folder / WEIGHTS_FILE)
    policy.eval()
    policy.requires_grad_(False)
    check_compatible(policy, obs, action_dim)
    logger.info("loaded %s policy from %s", cfg.kind, folder)
    return policy

"""Input checks the commands share: each turns a bad input into a one-line ``ValueError`` /
``FileNotFoundError`` (exit 2 in ``vls.cli``) before any heavy work starts.

    input_file(path, "reward program")   # exists, is a file, readable, text -> the Path
    check_device("cuda")                 # a torch device this machine has
    prepare_out(Path("outputs/run"), overwrite=False, owned=("episodes", "summary.json"))
"""

from __future__ import annotations

import shutil
from pathlib import Path

# Steering particles per chunk beyond which a run is refused before it allocates: the paper
# uses 10-20 and a CPU chunk at B=20 takes ~0.2 s; thousands only exhaust memory.
MAX_BATCH_SIZE = 4096


def input_file(path: str | Path, what: str = "file") -> Path:
    """``path`` if it names a readable text file; else a one-line error saying what it is."""
    from vls.config import read_text_file

    read_text_file(path, what)
    return Path(path)


def existing_file(path: str | Path, what: str = "file") -> Path:
    """``path`` if it names a readable file (binary allowed: HDF5, safetensors)."""
    from vls.config import file_path

    path = file_path(path, what)
    try:
        with path.open("rb") as f:
            f.read(1)
    except OSError as exc:
        raise ValueError(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    return path


def check_device(text: str | None) -> None:
    """Refuse a torch device this machine does not have (``cuda`` without CUDA, a bad name)."""
    if text is None or text == "cpu":
        return
    import torch

    try:
        device = torch.device(text)
    except (RuntimeError, ValueError):
        raise ValueError(f"--device {text!r} is not a torch device (cpu, cuda, cuda:0, mps)") from None
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"--device {text}: this machine has no usable CUDA GPU "
                             "(torch.cuda.is_available() is False); use --device cpu")
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise ValueError(f"--device {text}: only {torch.cuda.device_count()} CUDA device(s) here")
    elif device.type == "mps":
        if not (getattr(torch.backends, "mps", None) and torch.backends.mps.is_available()):
            raise ValueError(f"--device {text}: MPS is not available here; use --device cpu")


def check_batch_size(batch_size: int, key: str = "steering.batch_size") -> None:
    if batch_size > MAX_BATCH_SIZE:
        raise ValueError(f"{key}={batch_size} is above {MAX_BATCH_SIZE} particles per chunk "
                         "(the paper uses 10-20); a batch that large only runs out of memory")


def prepare_out(out: Path, *, overwrite: bool, owned: tuple[str, ...], command: str) -> None:
    """Refuse to write into a folder that already holds outputs, unless ``overwrite``; then
    remove the entries this command writes (``owned``) so old and new results never mix.

    A folder holding other things than ``owned`` is refused even with ``overwrite``: it is not
    this command's output folder, and nothing in it is deleted.
    """
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} is a file, not a folder")
    if not out.exists() or not any(out.iterdir()):
        return
    entries = {p.name for p in out.iterdir()}
    if entries <= {"config.yaml"} or (entries <= {"config.yaml", "episodes"}
                                       and not any((out / "episodes").iterdir())):
        return  # a run that stopped before its first episode: nothing to mix with
    foreign = sorted(entries - set(owned))
    if not overwrite:
        raise ValueError(f"--out {out} already holds results ({', '.join(sorted(entries)[:4])}"
                         f"{' …' if len(entries) > 4 else ''}); pass --overwrite to replace them "
                         "or choose another --out")
    if foreign:
        raise ValueError(f"--out {out} holds files {command} did not write ({', '.join(foreign[:4])}); "
                         "refusing to overwrite it: choose another --out")
    for name in owned:
        path = out / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()

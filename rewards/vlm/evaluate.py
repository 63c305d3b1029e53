"""Plan accuracy of a VLM backend on an instruction set (``vls vlm eval``).

An instruction set (YAML, ``heldout_instructions.yaml`` ships with the package) holds scenes —
objects as boxes (``centre``, ``size``, metres) — and items: an instruction, its scene and the
targets the task resolves (``object``; ``destination`` for a place) or ``refuse: true``.
``scene_request`` turns a scene into the ``RewardRequest`` a world would send (three keypoints
per object: top centre, top front edge, front face centre; the centres as estimates).

A plan is judged by what its accepted program rewards, so code and specs are scored alike:
``stage_target`` evaluates a stage on constant trajectories held at points on and above every
object (its keypoints, centre, top, 3 and 10 cm above the top, in and above it) and names the
object of the best one. Correct: the first stage's target is ``object`` and the last stage's is
``destination`` (``object`` again when there is none: touch, pick, open, push stay on it).
Directions (push, pull) and heights are not judged.
First try: correct with the first answer; after repair: correct within ``vlm.max_repairs``.
"""

from __future__ import annotations

import logging
import statistics
import time
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from rewards.vlm.errors import RewardGenerationFailed, VLMError
from rewards.vlm.schema import RewardRequest

logger = logging.getLogger(__name__)

HELDOUT = "heldout_instructions.yaml"


def load_instruction_set(path: str | Path | None = None) -> dict[str, Any]:
    """The instruction set at ``path`` (default: the bundled held-out set), checked."""
    import yaml

    if path is None:
        text = resources.files("rewards.vlm").joinpath(HELDOUT).read_text()
        where = HELDOUT
    else:
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"instruction set {p} does not exist")
        text, where = p.read_text(), str(p)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ValueError(f"instruction set {where}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict) or "scenes" not in data or "items" not in data:
        raise ValueError(f"instruction set {where}: needs 'scenes' and 'items'")
    for i, item in enumerate(data["items"]):
        if item.get("scene") not in data["scenes"]:
            raise ValueError(f"instruction set {where}: item {i} names unknown scene {item.get('scene')!r}")
        objs = data["scenes"][item["scene"]]
        for key in ("object", "destination"):
            if key in item and item[key] not in objs:
                raise ValueError(f"instruction set {where}: item {i}: {key} {item[key]!r} is not in "
                                 f"scene {item['scene']!r}")
        if not item.get("refuse") and "object" not in item:
            raise ValueError(f"instruction set {where}: item {i} needs 'object' or 'refuse: true'")
    return data


def scene_keypoints(objects: dict[str, dict]) -> tuple[list[list[float]], list[str], dict[str, list[float]]]:
    """(keypoints (K,3), labels, centres) of box objects: three keypoints each."""
    kp, labels, centres = [], [], {}
    for name, o in objects.items():
        c = np.asarray(o["centre"], dtype=float)
        sx, _sy, sz = (float(v) for v in o["size"])
        for p in (c + [0, 0, sz / 2], c + [-sx / 2, 0, sz / 2], c + [-sx / 2, 0, 0]):
            kp.append([round(float(v), 4) for v in p])
            labels.append(name)
        centres[name] = [float(v) for v in c]
    return kp, labels, centres


def scene_request(objects: dict[str, dict], instruction: str, horizon: int = 16) -> RewardRequest:
    kp, labels, centres = scene_keypoints(objects)
    return RewardRequest(instruction, kp, labels, None, horizon, centres)


def probe_points(request: RewardRequest) -> tuple[np.ndarray, list[str]]:
    """(points (N,3), object name per point) on, in and above every object."""
    kp = np.asarray(request.keypoints)
    pts, names = [], []
    for name in dict.fromkeys(request.labels):
        idx = [i for i, label in enumerate(request.labels) if label == name]
        centre = np.asarray(request.centres.get(name, kp[idx].mean(axis=0)))
        top = float(kp[idx, 2].max())
        cands = list(kp[idx]) + [centre, kp[idx].mean(axis=0)]
        cands += [np.array([centre[0], centre[1], top + dz]) for dz in (0.0, 0.03, 0.06, 0.10, 0.15)]
        pts += cands
        names += [name] * len(cands)
    return np.asarray(pts), names


def stage_target(program: Any, stage: int, request: RewardRequest) -> str:
    """The object whose probe point the stage rewards most (constant trajectories)."""
    import torch

    pts, names = probe_points(request)
    traj = torch.as_tensor(pts, dtype=torch.float64)[:, None, :].expand(-1, request.horizon, -1).contiguous()
    kp = torch.as_tensor(np.asarray(request.keypoints), dtype=torch.float64)
    with torch.no_grad():
        r = program.reward(stage, kp, traj).detach().cpu().numpy()
    return names[int(np.argmax(r))]


@dataclass
class ItemResult:
    """One instruction's outcome."""

    scene: str
    instruction: str
    expected: dict[str, Any]
    accepted: bool = False
    attempts: int = 0
    refused: bool = False
    targets: list[str] = field(default_factory=list)  # stage targets, in order
    correct_first_try: bool = False
    correct: bool = False
    seconds: float = 0.0
    error: str = ""


def judge(expected: dict[str, Any], targets: list[str]) -> bool:
    if expected.get("refuse"):
        return False
    if not targets or targets[0] != expected["object"]:
        return False
    # no destination: the plan must stay on the object (touch, pick and lift, open, push), not
    # carry it somewhere
    return targets[-1] == expected.get("destination", expected["object"])


def evaluate_item(vlm: Any, scene_name: str, objects: dict, item: dict[str, Any], horizon: int = 16) -> ItemResult:
    """Ask ``vlm`` (a ``VLMClient``) for one item's program and judge it."""
    expected = {k: item[k] for k in ("object", "destination", "refuse") if k in item}
    res = ItemResult(scene_name, item["instruction"], expected)
    request = scene_request(objects, item["instruction"], horizon)
    vlm.new_transcript()
    start = time.perf_counter()
    try:
        resp = vlm.generate_rewards(request)
    except RewardGenerationFailed as e:
        res.seconds = time.perf_counter() - start
        res.refused = True
        res.attempts = len(e.attempts)
        res.error = " ".join(str(e).split())[:400]
        res.correct = res.correct_first_try = bool(expected.get("refuse"))
        return res
    except VLMError as e:  # configuration errors: the whole eval cannot go on
        raise e
    res.seconds = time.perf_counter() - start
    res.accepted, res.attempts = True, resp.attempts
    res.targets = [stage_target(resp.program, s, request) for s in range(1, resp.program.num_stages + 1)]
    res.correct = judge(expected, res.targets)
    res.correct_first_try = res.correct and resp.attempts == 1
    return res


def summarize(rows: list[ItemResult]) -> dict[str, Any]:
    plannable = [r for r in rows if not r.expected.get("refuse")]
    refuse = [r for r in rows if r.expected.get("refuse")]
    secs = [r.seconds for r in rows]

    def frac(xs: list[bool]) -> float:
        return round(sum(xs) / len(xs), 4) if xs else 0.0

    return {
        "n": len(rows), "n_plannable": len(plannable), "n_refuse": len(refuse),
        "correct_first_try": frac([r.correct_first_try for r in plannable]),
        "correct_after_repair": frac([r.correct for r in plannable]),
        "accepted_first_try": frac([r.accepted and r.attempts == 1 for r in plannable]),
        "accepted_after_repair": frac([r.accepted for r in plannable]),
        "refused_plannable": frac([r.refused for r in plannable]),
        "refusals_correct": frac([r.correct for r in refuse]),
        "seconds_median": round(statistics.median(secs), 3) if secs else 0.0,
        "seconds_p90": round(float(np.percentile(secs, 90)), 3) if secs else 0.0,
        "seconds_total": round(sum(secs), 2),
    }


def evaluate(vlm: Any, data: dict[str, Any], horizon: int = 16, limit: int | None = None,
             progress: Any = None) -> dict[str, Any]:
    """Every item of ``data`` (at most ``limit``) -> {"summary": ..., "items": [...]}."""
    items = data["items"][:limit] if limit else data["items"]
    rows = []
    for item in items:
        rows.append(evaluate_item(vlm, item["scene"], data["scenes"][item["scene"]], item, horizon))
        if progress is not None:
            progress(rows[-1])
    return {"summary": summarize(rows), "items": [asdict(r) for r in rows]}

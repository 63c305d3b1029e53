"""Render the prompt templates in ``prompts/`` with a request's facts.

Templates use ``{name}`` placeholders (``{{`` and ``}}`` for literal braces). Rendering is a
plain substitution of known names by strings: no attribute access, indexing or evaluation, and
a placeholder without a value (or a value without a placeholder) is an error.
"""

from __future__ import annotations

import functools
import importlib
import re
from importlib import resources
from pathlib import Path

from rewards.vlm.schema import RewardRequest, StageRequest

REWARD_TEMPLATE = "reward_generation.txt"
SPEC_TEMPLATE = "reward_spec.txt"
SPEC_REPAIR_TEMPLATE = "spec_repair.txt"
STAGE_TEMPLATE = "stage_switch.txt"
REPAIR_TEMPLATE = "repair.txt"
STAGE_REPAIR_TEMPLATE = "stage_repair.txt"

_TOKEN = re.compile(r"\{\{|\}\}|\{([A-Za-z_][A-Za-z0-9_]*)\}|[{}]")


def render_template(template: str, values: dict[str, str], name: str = "template") -> str:
    """Replace each ``{key}`` by ``values[key]``; every key must be used exactly as given."""
    used: set[str] = set()

    def sub(m: re.Match) -> str:
        token = m.group(0)
        if token == "{{":
            return "{"
        if token == "}}":
            return "}"
        key = m.group(1)
        if key is None:
            raise ValueError(f"{name}: stray {token!r} at offset {m.start()}; write {token * 2} "
                             "for a literal brace")
        if key not in values:
            raise ValueError(f"{name}: placeholder {{{key}}} has no value; given {sorted(values)}")
        used.add(key)
        return str(values[key])

    out = _TOKEN.sub(sub, template)
    unused = set(values) - used
    if unused:
        raise ValueError(f"{name}: value(s) {sorted(unused)} have no placeholder in the template")
    return out


def prompt_file(name: str) -> Path:
    """``prompts/<name>``, found through ``importlib.resources`` on the ``prompts`` package
    (package data; no working directory). ``prompts`` holds no code: it is a namespace package,
    and under an editable install its ``__path__`` may also hold the finder's placeholder
    entry, which ``resources.files`` rejects; the first real folder is taken then."""
    try:
        root = Path(str(resources.files("prompts")))
    except (NotADirectoryError, TypeError):
        module = importlib.import_module("prompts")
        dirs = [Path(p) for p in module.__path__ if Path(p).is_dir()]
        if not dirs:
            raise FileNotFoundError("the prompts package has no folder; reinstall vls") from None
        root = dirs[0]
    path = root / name
    if not path.is_file():
        choices = sorted(p.name for p in root.iterdir()) if root.is_dir() else []
        raise FileNotFoundError(f"prompt template {name!r} not found in {root}; choose from {choices}")
    return path


@functools.lru_cache(maxsize=32)
def load_template(name: str) -> str:
    """Text of ``prompts/<name>`` (package data)."""
    return prompt_file(name).read_text()


def task_patterns(names: list[str] | tuple[str, ...]) -> str:
    """Joined ``prompts/task_patterns_<name>.txt`` snippets, or a note that there are none."""
    parts = [load_template(f"task_patterns_{n}.txt").strip() for n in names]
    return "\n\n".join(parts) if parts else "(no task-specific patterns for this scene)"


def keypoint_object_map(labels: list[str]) -> str:
    """``"red cube: 0, 1, 2"`` lines, objects in order of their first keypoint."""
    groups: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        groups.setdefault(label, []).append(i)
    return "\n".join(f"- {label}: {', '.join(map(str, idx))}" for label, idx in groups.items())


def keypoint_positions(keypoints: list[list[float]], labels: list[str]) -> str:
    """One ``"3: [0.512, -0.103, 0.045] (red cube)"`` line per keypoint, millimetre precision."""
    return "\n".join(
        f"- {i}: [{x:.3f}, {y:.3f}, {z:.3f}] ({label})"
        for i, ((x, y, z), label) in enumerate(zip(keypoints, labels, strict=True))
    )


def object_centres(centres: dict[str, list[float]]) -> str:
    """One ``"red cube: [0.512, -0.103, 0.020]"`` line per object, or a note that none is known."""
    if not centres:
        return "(not estimated: use the mean of an object's keypoints)"
    return "\n".join(f"- {name}: [{x:.3f}, {y:.3f}, {z:.3f}]" for name, (x, y, z) in centres.items())


def robot_frame(request: RewardRequest) -> str:
    """Where the robot stands and faces, in the words the templates use (world metres)."""
    (x, y, z), (fx, fy, _), (lx, ly, _) = request.robot_base, request.robot_forward, request.robot_left
    return (f"base at [{x:.3f}, {y:.3f}, {z:.3f}], facing [{fx:.2f}, {fy:.2f}, 0.00] (its forward); "
            f"its left is [{lx:.2f}, {ly:.2f}, 0.00]")


def render_reward_prompt(request: RewardRequest, patterns: list[str] | tuple[str, ...],
                         with_image: bool = True) -> str:
    """The full reward-generation prompt for ``request`` (the image travels beside the text)."""
    has_image = with_image and request.annotated_image is not None
    image_note = (
        "The annotated image of the scene follows; each keypoint is drawn with its index."
        if has_image else
        "No image is attached: use the keypoint list and object names above."
    )
    values = {
        "instruction": _one_line(request.instruction),
        "num_keypoints": str(request.num_keypoints),
        "keypoint_object_map": keypoint_object_map(request.labels),
        "keypoint_positions": keypoint_positions(request.keypoints, request.labels),
        "object_centres": object_centres(request.centres),
        "robot_frame": robot_frame(request),
        "horizon": str(request.horizon),
        "task_patterns": task_patterns(patterns),
        "image_note": image_note,
    }
    return render_template(load_template(REWARD_TEMPLATE), values, REWARD_TEMPLATE)


def render_spec_prompt(request: RewardRequest, with_image: bool = True) -> str:
    """The reward-spec prompt (``vlm.answer=spec``) for ``request``."""
    has_image = with_image and request.annotated_image is not None
    image_note = (
        "The annotated image of the scene follows; each keypoint is drawn with its index."
        if has_image else
        "No image is attached: use the object list and positions above."
    )
    values = {
        "instruction": _one_line(request.instruction),
        "keypoint_object_map": keypoint_object_map(request.labels),
        "keypoint_positions": keypoint_positions(request.keypoints, request.labels),
        "object_centres": object_centres(request.centres),
        "robot_frame": robot_frame(request),
        "image_note": image_note,
    }
    return render_template(load_template(SPEC_TEMPLATE), values, SPEC_TEMPLATE)


def render_spec_repair(reason: str, message: str, tries_left: int) -> str:
    """Follow-up message telling the model why its spec could not be used."""
    values = {"reason": reason, "message": short_message(message), "tries_left": str(tries_left)}
    return render_template(load_template(SPEC_REPAIR_TEMPLATE), values, SPEC_REPAIR_TEMPLATE)


def trigger_text(request: StageRequest) -> str:
    """Human words for the trigger, as the stage prompt explains them."""
    reward = "" if request.normalized_reward is None else f" (normalized reward {request.normalized_reward:.2f})"
    if request.trigger == "reward_high":
        return f"reward rose above the upper threshold{reward}"
    if request.trigger == "reward_low":
        return f"reward fell below the lower threshold{reward}"
    if request.trigger == "object_lost":
        return "object lost: the closed fingers came together"
    if request.gripper_closed is None:
        return "gripper changed state"
    return "gripper closed" if request.gripper_closed else "gripper opened"


def gripper_text(request: StageRequest) -> str:
    """The gripper's state now, with the measured finger opening when known."""
    state = {None: "unknown", True: "closed", False: "open"}[request.gripper_closed]
    if request.gripper_opening is None:
        return state
    return f"{state}, finger opening {request.gripper_opening:.2f} (0 = fingers touching, 1 = wide open)"


def render_stage_prompt(request: StageRequest, with_images: bool = True) -> str:
    """The stage-switch prompt for ``request``."""
    n_images = sum(im is not None for im in (request.initial_image, request.current_image)) if with_images else 0
    if n_images == 2:
        image_note = "Two images follow: 1. the initial scene with keypoint indices, 2. the scene now."
    elif n_images == 1:
        which = "initial scene with keypoint indices" if request.initial_image is not None else "scene now"
        image_note = f"One image follows: the {which}."
    else:
        image_note = "No images are attached: decide from the trigger, the stage and the reward."
    stages = "\n".join(f"- Stage {i}: {_one_line(d)}" for i, d in enumerate(request.stages, start=1))
    keypoint_info = keypoint_object_map(request.labels) if request.labels else "(not given)"
    reward = "unknown" if request.normalized_reward is None else f"{request.normalized_reward:.2f}"
    values = {
        "trigger": trigger_text(request),
        "instruction": _one_line(request.instruction),
        "stage_descriptions": stages,
        "current_stage": str(request.current_stage),
        "num_stages": str(request.num_stages),
        "normalized_reward": reward,
        "gripper": gripper_text(request),
        "keypoint_info": keypoint_info,
        "image_note": image_note,
    }
    return render_template(load_template(STAGE_TEMPLATE), values, STAGE_TEMPLATE)


def render_repair(reason: str, message: str, line: int | None, col: int | None, tries_left: int,
                  detail: str | None = None) -> str:
    """Follow-up message telling the model why its program was rejected: the reason, where
    (unless the message already starts with "line L"), the message and a short traceback."""
    location = ""
    if line is not None and not message.lstrip().lower().startswith("line"):
        location = f" at line {line}" + (f", column {col}" if col is not None else "")
    text = short_message(message)
    if detail:
        text += "\n" + short_message(detail, limit=400)
    values = {"reason": reason, "location": location, "message": text,
              "tries_left": str(tries_left)}
    return render_template(load_template(REPAIR_TEMPLATE), values, REPAIR_TEMPLATE)


def render_stage_repair(message: str, num_stages: int) -> str:
    values = {"message": short_message(message), "num_stages": str(num_stages)}
    return render_template(load_template(STAGE_REPAIR_TEMPLATE), values, STAGE_REPAIR_TEMPLATE)


def short_message(message: str, limit: int = 600) -> str:
    """The last lines of a (possibly traceback-long) message, at most ``limit`` characters."""
    text = message.strip()
    if len(text) <= limit:
        return text
    return "..." + text[-(limit - 3):]


def _one_line(text: str) -> str:
    return " ".join(str(text).split())

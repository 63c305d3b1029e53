"""Named presets (``configs/steering/<name>.yaml``): the VLS paper's Table 2 columns, and
``tabletop`` and ``libero``, the project's defaults for its own task world and for LIBERO (tuned
there; see the files).

Each file has a ``steering`` and a ``controller`` section; ``load_preset`` turns them into
configs, with ``--set``-style overrides (``"steering.batch_size=10"``) applied on top. A file may
also have a ``run`` section: top-level ``RunConfig`` options the preset sets (``preset_run``;
e.g. ``reperceive_on_stage`` for LIBERO).
"""

from __future__ import annotations

from vls.config import apply_overrides, from_dict, load_yaml, to_dict
from vls.controller import ControllerConfig
from vls.resources import config_path
from vls.steering.config import SteeringConfig

PRESETS = ("tabletop", "libero", "calvin", "libero_pro", "real_world")


def _preset_file(name: str) -> dict:
    if name not in PRESETS:
        raise ValueError(f"unknown steering preset {name!r}; choose from {list(PRESETS)}")
    data = load_yaml(config_path(f"steering/{name}.yaml"))
    unknown = set(data) - {"steering", "controller", "run"}
    if unknown:
        raise ValueError(f"preset {name!r} has unknown section(s) {sorted(unknown)}")
    return data


def preset_run(name: str) -> dict:
    """The preset's ``run`` section: {RunConfig option: value} (``{}`` without one)."""
    return dict(_preset_file(name).get("run") or {})


def load_preset(
    name: str, overrides: list[str] | None = None,
) -> tuple[SteeringConfig, ControllerConfig]:
    """``load_preset("calvin")`` -> (SteeringConfig, ControllerConfig) of that Table 2 column
    (``"tabletop"``: the project's tuned default for sim/)."""
    data = _preset_file(name)
    merged = {
        "steering": {**to_dict(SteeringConfig()), **(data.get("steering") or {})},
        "controller": {**to_dict(ControllerConfig()), **(data.get("controller") or {})},
    }
    merged = apply_overrides(merged, overrides or [])
    return (from_dict(SteeringConfig, merged["steering"], "steering"),
            from_dict(ControllerConfig, merged["controller"], "controller"))

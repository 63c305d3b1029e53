"""Named, seeded out-of-distribution perturbations of a task's nominal scene.

Each perturbation maps the nominal scene (objects + layout drawn in the training region, the
episode's targets, an rng of its own) to a new object list and layout:

- ``none``: the nominal scene.
- ``position``: the task objects are re-drawn outside the training region, still reachable.
- ``distractor``: 1-3 unseen non-box objects (mug, bowl, can, bottle, cone) in unseen colors
  are added around the task objects.
- ``swap``: the target cube exchanges places with another cube (and, with a plate role, the
  target plate with another plate) relative to the nominal layout.
- ``color``: non-target cubes and plates get unseen colors (and names, e.g. "yellow cube");
  targets keep their color word with a new tint.

The nominal layout comes from the episode seed alone, so ``swap`` with seed s is the ``none``
scene of seed s with the targets moved.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim.objects import (
    DISTRACTOR_SHAPES,
    OOD_COLORS,
    TINTS,
    ObjectSpec,
    distractor,
)
from sim.scene import OOD_REGION, REACH_REGION, LayoutConfig, Placement, sample_layout


@dataclass
class Scenario:
    """A scene under construction: objects (slot order), layout, targets (role -> name)."""

    objects: list[ObjectSpec]
    layout: dict[str, Placement]
    targets: dict[str, str]


PerturbFn = Callable[[Scenario, np.random.Generator, LayoutConfig], Scenario]
PERTURBATIONS: dict[str, PerturbFn] = {}


def register_perturbation(name: str):
    def deco(fn: PerturbFn) -> PerturbFn:
        if name in PERTURBATIONS:
            raise ValueError(f"perturbation {name!r} is registered twice")
        PERTURBATIONS[name] = fn
        return fn

    return deco


def get_perturbation(name: str) -> PerturbFn:
    if name not in PERTURBATIONS:
        raise ValueError(f"unknown perturbation {name!r}; choose from {sorted(PERTURBATIONS)}")
    return PERTURBATIONS[name]


@register_perturbation("none")
def _none(scene: Scenario, rng: np.random.Generator, cfg: LayoutConfig) -> Scenario:
    return scene


@register_perturbation("position")
def _position(scene: Scenario, rng: np.random.Generator, cfg: LayoutConfig) -> Scenario:
    regions = {o.name: OOD_REGION for o in scene.objects}
    layout = sample_layout(scene.objects, regions, rng, cfg)
    return Scenario(list(scene.objects), layout, dict(scene.targets))


@register_perturbation("distractor")
def _distractor(scene: Scenario, rng: np.random.Generator, cfg: LayoutConfig,
                count: tuple[int, int] = (1, 3)) -> Scenario:
    n = int(rng.integers(count[0], count[1] + 1))
    shapes = rng.choice(DISTRACTOR_SHAPES, size=n, replace=False)
    colors = rng.choice(sorted(OOD_COLORS), size=n, replace=False)
    extra = [distractor(str(s), str(c)) for s, c in zip(shapes, colors, strict=True)]
    radius = {o.name: o.footprint_radius for o in scene.objects}
    layout = sample_layout(extra, {o.name: REACH_REGION for o in extra}, rng, cfg,
                           fixed=scene.layout, extra_radius=radius)
    return Scenario(list(scene.objects) + extra, layout, dict(scene.targets))


@register_perturbation("swap")
def _swap(scene: Scenario, rng: np.random.Generator, cfg: LayoutConfig) -> Scenario:
    layout = dict(scene.layout)
    by_name = {o.name: o for o in scene.objects}
    for target in scene.targets.values():
        kind = by_name[target].kind
        others = [o.name for o in scene.objects if o.kind == kind and o.name != target]
        if not others:
            continue
        other = str(rng.choice(others))
        a, b = layout[target], layout[other]
        # positions trade places; each object keeps its own yaw
        layout[target] = Placement(b.x, b.y, a.yaw)
        layout[other] = Placement(a.x, a.y, b.yaw)
    return Scenario(list(scene.objects), layout, dict(scene.targets))


@register_perturbation("color")
def _color(scene: Scenario, rng: np.random.Generator, cfg: LayoutConfig) -> Scenario:
    targets = set(scene.targets.values())
    recolor = [o for o in scene.objects if o.name not in targets and o.role in ("cube", "plate")]
    palette = rng.permutation(sorted(OOD_COLORS))
    new_colors = iter(palette)
    objects, layout = [], {}
    for obj in scene.objects:
        if obj in recolor:
            color = str(next(new_colors))
            kind_word = obj.name.rsplit(" ", 1)[-1]
            new = dataclasses.replace(obj, name=f"{color} {kind_word}", rgb=OOD_COLORS[color],
                                      color=color)
        elif obj.name in targets and obj.color in TINTS:
            new = dataclasses.replace(obj, rgb=TINTS[obj.color])
        else:
            new = obj
        objects.append(new)
        layout[new.name] = scene.layout[obj.name]
    return Scenario(objects, layout, dict(scene.targets))

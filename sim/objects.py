"""Tabletop objects: cubes, plates and trimesh-built distractors (mug, bowl, can, bottle, cone).

An :class:`ObjectSpec` says what an object is (name, kind, shape, size, color); the scene
builder turns it into MJCF. Non-box objects are triangle meshes generated here with trimesh
and embedded into the model as mesh assets (no files, no downloads); MuJoCo collides with
their convex hull and renders the true surface. ``object_mesh`` returns the same trimesh.

Sizes are metres; each object's local (body) frame has its origin at the centre of the object's
bounding box, z up, so a cube resting on the table has its origin 2 cm above the table.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import trimesh

# kind codes of the observation's ``objects`` rows
KIND_CUBE, KIND_PLATE, KIND_OTHER = 0, 1, 2
KIND_NAMES = {KIND_CUBE: "cube", KIND_PLATE: "plate", KIND_OTHER: "other"}

CUBE_SIZE = 0.04          # edge [m]
CUBE_MASS = 0.05          # [kg]
PLATE_RADIUS = 0.065      # [m]
PLATE_HEIGHT = 0.008      # [m]

# Colors seen in training and colors kept for out-of-distribution tests (RGB in [0, 1]).
TRAIN_COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.12, 0.10),
    "green": (0.15, 0.70, 0.20),
    "blue": (0.12, 0.25, 0.85),
}
OOD_COLORS: dict[str, tuple[float, float, float]] = {
    "yellow": (0.95, 0.85, 0.10),
    "purple": (0.55, 0.20, 0.75),
    "orange": (0.98, 0.50, 0.05),
    "cyan": (0.10, 0.80, 0.85),
    "pink": (0.97, 0.55, 0.75),
    "brown": (0.50, 0.32, 0.16),
    "white": (0.95, 0.95, 0.93),
    "black": (0.08, 0.08, 0.08),
}
# New tints of the training colors (same color word, shifted shade) for the ``color`` perturbation.
TINTS: dict[str, tuple[float, float, float]] = {
    "red": (0.62, 0.05, 0.12),
    "green": (0.40, 0.80, 0.10),
    "blue": (0.20, 0.50, 0.95),
}

DISTRACTOR_SHAPES = ("mug", "bowl", "can", "bottle", "cone")


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a scene.

    name: human name used in instructions and outcomes ("red cube"); body: MuJoCo body name.
    kind: KIND_CUBE / KIND_PLATE / KIND_OTHER; shape: "box", "plate" or a DISTRACTOR_SHAPES
    entry; rgb: color; movable: free joint (True) or a static mocap body (plates).
    role: the slot the task gives it ("cube", "plate", "distractor").
    """

    name: str
    kind: int
    shape: str
    rgb: tuple[float, float, float]
    role: str
    movable: bool = True
    mass: float = CUBE_MASS
    color: str = field(default="")

    def __post_init__(self):
        if self.kind not in KIND_NAMES:
            raise ValueError(f"object {self.name!r}: kind {self.kind} is not one of {sorted(KIND_NAMES)}")
        if self.shape not in ("box", "plate", *DISTRACTOR_SHAPES):
            raise ValueError(
                f"object {self.name!r}: unknown shape {self.shape!r}; choose from "
                f"{['box', 'plate', *DISTRACTOR_SHAPES]}"
            )
        if len(self.rgb) != 3 or not all(0.0 <= c <= 1.0 for c in self.rgb):
            raise ValueError(f"object {self.name!r}: rgb must be 3 values in [0, 1], got {self.rgb}")

    @property
    def body(self) -> str:
        return self.name.replace(" ", "_")

    @property
    def footprint_radius(self) -> float:
        """Radius [m] of a circle around the footprint, for spacing objects apart."""
        if self.shape == "box":
            return CUBE_SIZE * np.sqrt(0.5)
        if self.shape == "plate":
            return PLATE_RADIUS
        bounds = shape_mesh(self.shape).bounds
        return float(np.max(np.linalg.norm(bounds[:, :2], axis=1)))

    @property
    def rest_height(self) -> float:
        """Height [m] of the body origin above the table when the object rests on it."""
        return float(-shape_mesh(self.shape).bounds[0, 2])


def cube(color: str, rgb=None, role: str = "cube") -> ObjectSpec:
    rgb = rgb or TRAIN_COLORS.get(color) or OOD_COLORS[color]
    return ObjectSpec(f"{color} cube", KIND_CUBE, "box", tuple(rgb), role, color=color)


def plate(color: str, rgb=None, role: str = "plate") -> ObjectSpec:
    rgb = rgb or TRAIN_COLORS.get(color) or OOD_COLORS[color]
    return ObjectSpec(f"{color} plate", KIND_PLATE, "plate", tuple(rgb), role, movable=False,
                      mass=0.2, color=color)


def distractor(shape: str, color: str) -> ObjectSpec:
    mass = {"mug": 0.15, "bowl": 0.12, "can": 0.2, "bottle": 0.2, "cone": 0.08}[shape]
    return ObjectSpec(f"{color} {shape}", KIND_OTHER, shape, OOD_COLORS[color], "distractor",
                      mass=mass, color=color)


@functools.cache
def shape_mesh(shape: str) -> trimesh.Trimesh:
    """The object's surface as a trimesh in its body frame (origin at the bounding-box centre).

    Cached: do not modify the returned mesh in place (copy it).
    """
    if shape == "box":
        mesh = trimesh.creation.box(extents=[CUBE_SIZE] * 3)
    elif shape == "plate":
        mesh = trimesh.creation.cylinder(radius=PLATE_RADIUS, height=PLATE_HEIGHT, sections=48)
    elif shape == "mug":
        mesh = _mug()
    elif shape == "bowl":
        mesh = _revolved([(0.0, 0.0), (0.035, 0.0), (0.055, 0.025), (0.065, 0.05),
                          (0.058, 0.05), (0.049, 0.027), (0.030, 0.006), (0.0, 0.006)])
    elif shape == "can":
        mesh = trimesh.creation.cylinder(radius=0.033, height=0.12, sections=32)
    elif shape == "bottle":
        mesh = _revolved([(0.0, 0.0), (0.032, 0.0), (0.032, 0.12), (0.014, 0.16), (0.014, 0.19),
                          (0.0, 0.19)])
    elif shape == "cone":
        mesh = trimesh.creation.cone(radius=0.04, height=0.10, sections=32)
    else:
        raise ValueError(f"unknown shape {shape!r}; choose from {['box', 'plate', *DISTRACTOR_SHAPES]}")
    mesh.merge_vertices()
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    return mesh


def _revolved(profile: list[tuple[float, float]], sections: int = 32) -> trimesh.Trimesh:
    """Surface of revolution about z of a closed (r, z) profile that starts and ends on the axis."""
    return trimesh.creation.revolve(np.asarray(profile, dtype=float), sections=sections)


def _mug() -> trimesh.Trimesh:
    wall = _revolved([(0.0, 0.0), (0.04, 0.0), (0.04, 0.09), (0.034, 0.09), (0.034, 0.008),
                      (0.0, 0.008)])
    handle = trimesh.creation.torus(major_radius=0.025, minor_radius=0.007,
                                    major_sections=24, minor_sections=10)
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    handle.apply_translation([0.045, 0.0, 0.045])
    # keep only the outer half of the ring so it does not pierce the wall
    keep = handle.triangles_center[:, 0] > 0.04
    handle.update_faces(keep)
    handle.remove_unreferenced_vertices()
    return trimesh.util.concatenate([wall, handle])

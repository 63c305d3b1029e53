"""Scene builder: sampling regions, seeded object layouts, and the MJCF of a tabletop scene.

The robot base sits at the world origin on a table whose top is the plane z = 0; objects are
placed in front of it (+x). A layout maps each object name to a :class:`Placement` (x, y, yaw)
on the table; :func:`sample_layout` draws one from regions with a minimum clearance between
footprints and names the object it could not place. :func:`build_spec` turns object specs and
a layout into a ``mujoco.MjSpec`` (panda.xml + table + objects + light + front camera).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim import robot
from sim.objects import CUBE_SIZE, ObjectSpec, shape_mesh

logger = logging.getLogger(__name__)

TABLE_HALF = (0.75, 0.85, 0.02)      # half extents [m]
TABLE_CENTER = (0.40, 0.0)           # x, y of the table centre [m]; the top is z = 0
# Arm geoms use contype 2 / conaffinity 1 (see panda.xml); the world uses 1 / 3 so that
# arm-world and world-world pairs collide but arm-arm pairs do not.
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 3


class SceneError(ValueError):
    """A scene could not be built (e.g. an object found no free spot); names the object."""


@dataclass(frozen=True)
class Region:
    """Axis-aligned box on the table, optionally minus an inner box and clipped to a reach ring.

    x, y: (low, high) [m]; exclude: ((x_lo, x_hi), (y_lo, y_hi)) cut out of it or None;
    r: (low, high) distance from the robot base [m].
    """

    x: tuple[float, float]
    y: tuple[float, float]
    exclude: tuple[tuple[float, float], tuple[float, float]] | None = None
    r: tuple[float, float] = (0.0, 10.0)

    def __post_init__(self):
        for name in ("x", "y", "r"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"Region.{name} = {(lo, hi)} must have low < high")

    def contains(self, x: float, y: float) -> bool:
        if not (self.x[0] <= x <= self.x[1] and self.y[0] <= y <= self.y[1]):
            return False
        if not self.r[0] <= np.hypot(x, y) <= self.r[1]:
            return False
        if self.exclude is not None:
            (ex0, ex1), (ey0, ey1) = self.exclude
            if ex0 <= x <= ex1 and ey0 <= y <= ey1:
                return False
        return True

    def sample(self, rng: np.random.Generator, tries: int = 1000) -> tuple[float, float]:
        for _ in range(tries):
            x, y = rng.uniform(self.x[0], self.x[1]), rng.uniform(self.y[0], self.y[1])
            if self.contains(x, y):
                return float(x), float(y)
        raise SceneError(f"region {self} has (almost) no area: no point found in {tries} draws")


# Training region (where play data puts task objects) and the reachable area around it.
TRAIN_REGION = Region(x=(0.40, 0.65), y=(-0.20, 0.20))
REACH_REGION = Region(x=(0.32, 0.72), y=(-0.36, 0.36), r=(0.32, 0.72))
OOD_REGION = Region(x=REACH_REGION.x, y=REACH_REGION.y, r=REACH_REGION.r,
                    exclude=((0.38, 0.67), (-0.22, 0.22)))


@dataclass(frozen=True)
class Placement:
    """Where an object rests: x, y [m] on the table, yaw [rad] about z."""

    x: float
    y: float
    yaw: float = 0.0


@dataclass
class LayoutConfig:
    """How objects are scattered: clearance between footprints, yaw jitter, attempts."""

    min_gap: float = 0.03          # free space between two footprints [m]
    cube_yaw_range: float = 0.25   # cubes get yaw ~ U(-range, range) [rad]
    other_yaw_range: float = float(np.pi)
    max_tries: int = 200           # draws per object before a restart
    max_restarts: int = 20

    def __post_init__(self):
        if self.min_gap < 0:
            raise ValueError(f"min_gap must be >= 0, got {self.min_gap}")
        if self.max_tries < 1 or self.max_restarts < 1:
            raise ValueError(f"max_tries and max_restarts must be >= 1, got {self.max_tries}, "
                             f"{self.max_restarts}")
        if self.cube_yaw_range < 0 or self.other_yaw_range < 0:
            raise ValueError("yaw ranges must be >= 0")


def sample_layout(
    objects: list[ObjectSpec],
    regions: dict[str, Region],
    rng: np.random.Generator,
    cfg: LayoutConfig | None = None,
    fixed: dict[str, Placement] | None = None,
    extra_radius: dict[str, float] | None = None,
) -> dict[str, Placement]:
    """Seeded rejection sampling of non-overlapping placements.

    objects: specs to place, in order; regions: object name -> Region; fixed: placements already
    taken (kept, and avoided), with their footprint radii in extra_radius (default: a cube's).
    Restarts the whole draw up to ``cfg.max_restarts`` times; then raises SceneError naming the
    object that found no free spot.
    """
    cfg = cfg or LayoutConfig()
    fixed = dict(fixed or {})
    radius = {o.name: o.footprint_radius for o in objects}
    if extra_radius:
        radius.update(extra_radius)
    missing = [o.name for o in objects if o.name not in regions and o.name not in fixed]
    if missing:
        raise SceneError(f"no sampling region for {missing}; regions are given for {sorted(regions)}")
    failed = objects[0].name if objects else ""
    for _ in range(cfg.max_restarts):
        layout = dict(fixed)
        for obj in objects:
            if obj.name in layout:
                continue
            spot = _free_spot(obj, regions[obj.name], layout, radius, rng, cfg)
            if spot is None:
                failed = obj.name
                break
            yaw_range = cfg.cube_yaw_range if obj.shape == "box" else cfg.other_yaw_range
            yaw = float(rng.uniform(-yaw_range, yaw_range)) if yaw_range > 0 else 0.0
            layout[obj.name] = Placement(spot[0], spot[1], yaw)
        else:
            return layout
    raise SceneError(
        f"could not place {failed!r} in {regions[failed]} ({cfg.max_restarts} restarts x "
        f"{cfg.max_tries} tries, min_gap={cfg.min_gap} m, other objects {sorted(radius)}); "
        "use fewer objects, a larger region or a smaller layout.min_gap"
    )


def _free_spot(obj, region, layout, radius, rng, cfg) -> tuple[float, float] | None:
    for _ in range(cfg.max_tries):
        x, y = region.sample(rng)
        if all(
            np.hypot(x - p.x, y - p.y) >= radius[obj.name] + radius.get(n, CUBE_SIZE) + cfg.min_gap
            for n, p in layout.items()
        ):
            return x, y
    return None


@dataclass
class CameraConfig:
    """Static front camera: position, look-at point [m] and vertical field of view [deg]."""

    front_pos: tuple[float, float, float] = (1.30, 0.0, 0.72)
    front_target: tuple[float, float, float] = (0.47, 0.0, 0.02)
    front_fovy: float = 50.0

    def __post_init__(self):
        if not 1.0 < self.front_fovy < 170.0:
            raise ValueError(f"front_fovy must be in (1, 170) degrees, got {self.front_fovy}")
        if np.allclose(self.front_pos, self.front_target):
            raise ValueError("front_pos and front_target must differ")


@dataclass
class SceneSpec:
    """Everything needed to build one scene's MJCF: the objects and where they start."""

    objects: list[ObjectSpec]
    layout: dict[str, Placement]
    camera: CameraConfig = field(default_factory=CameraConfig)

    def signature(self) -> tuple:
        """Objects' identity (names, shapes, colors) without positions: same => same model."""
        return tuple((o.name, o.shape, o.rgb, o.movable) for o in self.objects), self.camera


def look_at_quat(pos, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """MuJoCo camera orientation (w, x, y, z) looking from ``pos`` at ``target`` (camera -z)."""
    pos, target, up = (np.asarray(v, dtype=float) for v in (pos, target, up))
    back = pos - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("camera looks straight along the up vector; move it or its target")
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    mat = np.stack([right, cam_up, back], axis=1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.ravel())
    return quat


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def build_spec(scene: SceneSpec) -> mujoco.MjSpec:
    """MjSpec of panda.xml + table + objects at their layout + light + front camera."""
    spec = mujoco.MjSpec.from_file(str(robot.MJCF_PATH))
    spec.modelname = "vls_tabletop"
    spec.option.timestep = 0.002
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.map.znear = 0.01
    spec.visual.map.zfar = 5.0
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.stat.center = [0.4, 0.0, 0.2]
    spec.stat.extent = 1.2

    world = spec.worldbody
    table_mat = spec.add_material(name="table_mat")
    table_mat.rgba = [0.78, 0.70, 0.58, 1.0]
    world.add_geom(
        name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[TABLE_CENTER[0], TABLE_CENTER[1], -TABLE_HALF[2]], size=list(TABLE_HALF),
        material="table_mat", contype=WORLD_CONTYPE, conaffinity=WORLD_CONAFFINITY,
        friction=[1.0, 0.005, 0.0001],
    )
    world.add_light(name="top_light", pos=[0.5, 0.0, 2.0], dir=[0.0, 0.0, -1.0],
                    diffuse=[0.6, 0.6, 0.6], specular=[0.1, 0.1, 0.1], castshadow=True)
    world.add_camera(name="front", pos=list(scene.camera.front_pos),
                     quat=list(look_at_quat(scene.camera.front_pos, scene.camera.front_target)),
                     fovy=scene.camera.front_fovy)

    for obj in scene.objects:
        if obj.name not in scene.layout:
            raise SceneError(f"object {obj.name!r} has no placement in the layout")
        _add_object(spec, obj, scene.layout[obj.name])
    return spec


# contact parameters of objects: sliding and torsional friction (condim 4) on what the fingers
# grip; plates only ever support a cube
_GRIPPABLE_SURFACE = dict(condim=4, friction=[1.0, 0.01, 0.0005])
_PLATE_SURFACE = dict(friction=[1.0, 0.005, 0.0001])


def _add_object(spec: mujoco.MjSpec, obj: ObjectSpec, place: Placement) -> None:
    pos = [place.x, place.y, obj.rest_height]
    body = spec.worldbody.add_body(name=obj.body, pos=pos, quat=list(yaw_quat(place.yaw)))
    if obj.movable:
        body.add_freejoint(name=f"{obj.body}_free")
    common = dict(
        name=f"{obj.body}_geom", rgba=[*obj.rgb, 1.0], contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY, mass=obj.mass,
    )
    if obj.shape == "box":
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[CUBE_SIZE / 2] * 3, **_GRIPPABLE_SURFACE,
                      **common)
        return
    # Plates are a 48-sided prism mesh, not a cylinder geom: MuJoCo 4.0.1's multi-point box-
    # cylinder collision reports phantom contacts ~9 cm deep when a tilted cube lands on the
    # thin disc, and the solver fires the cube off the plate at 1-3 m/s (13% of tilted,
    # spinning drops; 0% with the prism).
    mesh = shape_mesh(obj.shape)
    asset = spec.add_mesh(name=f"{obj.body}_mesh", uservert=mesh.vertices.ravel().tolist(),
                          userface=mesh.faces.ravel().tolist())
    asset.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_CONVEX
    surface = _PLATE_SURFACE if obj.shape == "plate" else _GRIPPABLE_SURFACE
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=asset.name, **surface, **common)

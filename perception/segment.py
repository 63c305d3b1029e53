"""Segmenters: object names -> per-object pixel masks, behind a small registry.

- ``oracle``: the simulator's segmentation render (geom ids) mapped to object names through
  ``env.geom_to_object``, as ReKep's simulation code does.
- ``classical``: no simulator labels. RANSAC finds the table plane (Open3D), points above it
  are split by pixel color family (OpenCV HSV) and clustered in 3-D with DBSCAN (Open3D); each
  cluster is named by color and a shape class from its height above the table; a name such as
  ``"red cube"`` takes the largest unclaimed cluster that is red and compact.
- ``sam``: Segment Anything masks (a local checkpoint that the user points to), named the same
  way as classical clusters.

Every segmenter has ``segment(view, names) -> {name: (H, W) bool mask}``; a name missing from
the result was not seen. Unknown or ungroundable names raise :class:`ObjectNotFoundError`.
:func:`clean_masks` then erodes masks and drops ones too small or too large.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from perception.backproject import point_map
from perception.errors import CheckpointError, NoTableError, ObjectNotFoundError
from perception.naming import (
    COLOR_NAMES,
    FAMILIES,
    SHAPE_CLASS,
    ColorThresholds,
    ObjectQuery,
    color_families,
    parse_name,
    segment_color,
    shape_class,
)
from perception.view import View

logger = logging.getLogger(__name__)

SEGMENTERS: dict[str, Callable[..., Segmenter]] = {}
NON_OBJECTS = ("table", "robot")


def register_segmenter(name: str):
    """Class decorator: ``@register_segmenter("oracle")`` adds a segmenter to the registry."""

    def wrap(cls):
        SEGMENTERS[name] = cls
        return cls

    return wrap


@dataclass
class ClassicalConfig:
    """Table removal, clustering and naming thresholds of the classical segmenter (metres)."""

    plane_distance: float = 0.004       # RANSAC inlier distance to the table plane
    plane_iterations: int = 300
    plane_sample: int = 6000            # points RANSAC sees (a seeded random subset)
    min_table_fraction: float = 0.15    # share of valid pixels the table must cover
    max_table_tilt_deg: float = 10.0    # the table normal must be this close to world +z
    min_height: float = 0.004           # points lower than this above the table are table
    max_height: float = 0.35            # higher points are ignored (arm, camera rig)
    dbscan_eps: float = 0.01            # DBSCAN radius, metres ...
    dbscan_eps_pixels: float = 2.5      # ... at least this many pixel footprints at that depth
    dbscan_min_points: int = 5
    flat_height: float = 0.025          # segments lower than this are "flat" (plates)
    tall_height: float = 0.07           # ... this high or higher are "tall" (mugs, bottles)
    max_extent: float = 0.35            # longest footprint side an object may have
    ground_height: float = 0.02         # a segment whose lowest points are below this rests on the table
    min_family_pixels: int = 20         # ignore color families with fewer above-table pixels
    colors: ColorThresholds = field(default_factory=ColorThresholds)

    def __post_init__(self) -> None:
        positive = ("plane_distance", "dbscan_eps", "dbscan_eps_pixels", "flat_height",
                    "max_extent", "max_height")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"classical.{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.min_table_fraction < 1:
            raise ValueError(f"classical.min_table_fraction must be in (0, 1), got {self.min_table_fraction}")
        if not 0 <= self.max_table_tilt_deg < 90:
            raise ValueError(f"classical.max_table_tilt_deg must be in [0, 90), got {self.max_table_tilt_deg}")
        if not 0 < self.flat_height < self.tall_height:
            raise ValueError("classical.flat_height must be > 0 and below classical.tall_height")
        if self.min_height < 0 or self.min_height >= self.max_height:
            raise ValueError("classical.min_height must be >= 0 and below max_height")
        for name in ("plane_iterations", "plane_sample", "dbscan_min_points"):
            if getattr(self, name) < 1:
                raise ValueError(f"classical.{name} must be >= 1, got {getattr(self, name)}")
        if isinstance(self.colors, dict):
            self.colors = ColorThresholds(**self.colors)


@dataclass
class SamConfig:
    """Segment Anything hook: a local checkpoint (never downloaded) and its model type."""

    checkpoint: str | None = None      # e.g. ~/models/sam_vit_b_01ec64.pth
    model_type: str = "vit_b"           # vit_b | vit_l | vit_h, must match the checkpoint
    device: str = "cpu"
    points_per_side: int = 16

    def __post_init__(self) -> None:
        if self.model_type not in ("vit_b", "vit_l", "vit_h", "default"):
            raise ValueError(f"sam.model_type must be vit_b, vit_l, vit_h or default, got {self.model_type!r}")
        if self.points_per_side < 1:
            raise ValueError(f"sam.points_per_side must be >= 1, got {self.points_per_side}")


@dataclass
class SegmentConfig:
    """Which segmenter, and the mask clean-up every segmenter's output goes through."""

    name: str = "oracle"
    min_mask_pixels: int = 25           # smaller masks (after erosion) are dropped
    max_mask_fraction: float = 0.4      # masks covering more of the image are dropped
    erode_pixels: int = 1               # erode masks to drop mixed depth/color edge pixels
    classical: ClassicalConfig = field(default_factory=ClassicalConfig)
    sam: SamConfig = field(default_factory=SamConfig)

    def __post_init__(self) -> None:
        if self.name not in SEGMENTERS:
            raise ValueError(f"unknown segmenter {self.name!r}; choose from {sorted(SEGMENTERS)}")
        if self.min_mask_pixels < 1:
            raise ValueError(f"segmentation.min_mask_pixels must be >= 1, got {self.min_mask_pixels}")
        if not 0 < self.max_mask_fraction <= 1:
            raise ValueError(f"segmentation.max_mask_fraction must be in (0, 1], got {self.max_mask_fraction}")
        if self.erode_pixels < 0:
            raise ValueError(f"segmentation.erode_pixels must be >= 0, got {self.erode_pixels}")


class Segmenter:
    """Interface: ``segment(view, names)`` -> {name: (H, W) bool mask} for the names it found."""

    def segment(self, view: View, names: Sequence[str]) -> dict[str, np.ndarray]:
        raise NotImplementedError


def make_segmenter(
    config: SegmentConfig, *, geom_to_object: Mapping[int, str] | None = None,
    workspace: np.ndarray | None = None, seed: int = 0,
) -> Segmenter:
    """Build the configured segmenter.

    geom_to_object: {geom id: object name} (the oracle needs it). workspace: (3, 2) world
    bounds [[lo, hi] per axis]; label-free segmenters ignore regions whose centroid lies
    outside (the robot's base, the far end of the table). seed: RANSAC's random stream.
    """
    if config.name not in SEGMENTERS:
        raise ValueError(f"unknown segmenter {config.name!r}; choose from {sorted(SEGMENTERS)}")
    return SEGMENTERS[config.name](config, geom_to_object=geom_to_object, workspace=workspace,
                                   seed=seed)


def clean_masks(
    masks: Mapping[str, np.ndarray], valid: np.ndarray, config: SegmentConfig,
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Erode masks, restrict them to valid depth, drop too small / too large ones.

    Returns (kept {name: mask}, dropped {name: reason}).
    """
    kept, dropped = {}, {}
    total = valid.size
    kernel = np.ones((3, 3), np.uint8)
    for name, mask in masks.items():
        m = np.asarray(mask, dtype=bool)
        raw = int(m.sum())
        if raw > config.max_mask_fraction * total:
            dropped[name] = f"mask covers {raw / total:.0%} of the image (> max_mask_fraction)"
            continue
        full = m & valid
        m = full
        if config.erode_pixels:
            eroded = (cv2.erode(full.astype(np.uint8), kernel, iterations=config.erode_pixels) > 0)
            # A thin or far object may vanish under erosion; then the uneroded mask is kept.
            if eroded.sum() >= config.min_mask_pixels:
                m = eroded
        if m.sum() < config.min_mask_pixels:
            dropped[name] = f"mask has {int(m.sum())} valid pixels (< min_mask_pixels)"
            continue
        kept[name] = m
    return kept, dropped


# ---------------------------------------------------------------------------------------------
# oracle


@register_segmenter("oracle")
class OracleSegmenter(Segmenter):
    """Masks from the simulator's geom-id segmentation render."""

    def __init__(self, config: SegmentConfig | None = None, *,
                 geom_to_object: Mapping[int, str] | None = None, workspace=None, seed: int = 0):
        del workspace, seed  # simulator labels need no region of interest and no randomness
        if geom_to_object is None:
            raise ValueError(
                "the oracle segmenter needs geom_to_object (env.geom_to_object); use "
                "--segmenter classical for scenes without simulator labels"
            )
        self.geom_to_object = dict(geom_to_object)
        self.known = sorted({n for n in self.geom_to_object.values() if n not in NON_OBJECTS})

    def segment(self, view: View, names: Sequence[str]) -> dict[str, np.ndarray]:
        unknown = [n for n in names if n not in self.known]
        if unknown:
            raise ObjectNotFoundError(
                f"no object named {unknown} in this scene; its objects are {self.known}", unknown
            )
        if view.seg is None:
            raise ValueError(
                f"camera {view.name!r} has no segmentation image; render with seg or use the "
                "classical segmenter"
            )
        seg = np.asarray(view.seg, dtype=np.int64)
        index = {name: i for i, name in enumerate(names)}
        lut = np.full(max(max(self.geom_to_object, default=0), int(seg.max(initial=0))) + 2, -1)
        for gid, obj in self.geom_to_object.items():
            if obj in index and gid >= 0:
                lut[gid + 1] = index[obj]
        labels = lut[np.clip(seg, -1, None) + 1]
        masks = {}
        for name, i in index.items():
            m = labels == i
            if m.any():
                masks[name] = m
        return masks


# ---------------------------------------------------------------------------------------------
# classical


@dataclass
class Segment:
    """A candidate object region: its pixels, color name, shape class and size."""

    rows: np.ndarray        # (n,) pixel rows v
    cols: np.ndarray        # (n,) pixel columns u
    image_shape: tuple[int, int]
    color: str
    shape: str              # "flat", "compact" or "tall"
    height: float           # metres above the table (95th percentile)
    bottom: float           # metres above the table (3rd percentile): ~0 when resting on it
    extent: float           # longest side of the footprint, metres
    centroid: np.ndarray    # (3,) world mean of its points
    pixels: int

    def grounded(self, config: ClassicalConfig) -> bool:
        return self.bottom < config.ground_height

    @property
    def mask(self) -> np.ndarray:
        """(H, W) bool."""
        m = np.zeros(self.image_shape, bool)
        m[self.rows, self.cols] = True
        return m


def fit_table(points: np.ndarray, config: ClassicalConfig, seed: int = 0) -> np.ndarray:
    """RANSAC-fit the table: the largest near-horizontal plane among ``points`` (N, 3).

    Returns plane (4,) ``[a, b, c, d]`` with unit normal pointing up (+z), ``a x + b y + c z +
    d = 0``. Raises :class:`NoTableError` when no horizontal plane covers enough points.
    """
    import open3d as o3d

    n = len(points)
    if n < 3:
        raise NoTableError(f"only {n} valid depth points: too few to find a table plane")
    rng = np.random.default_rng(seed)
    sample = points if n <= config.plane_sample else points[rng.choice(n, config.plane_sample, replace=False)]
    o3d.utility.random.seed(seed)
    cos_tilt = np.cos(np.radians(config.max_table_tilt_deg))
    remaining = sample
    best = None
    for _ in range(3):  # a wall or a box side may be found first: look for up to 3 planes
        if len(remaining) < 3:
            break
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(remaining))
        plane, inliers = pcd.segment_plane(
            config.plane_distance, ransac_n=3, num_iterations=config.plane_iterations
        )
        plane = np.asarray(plane, dtype=np.float64)
        plane /= np.linalg.norm(plane[:3])
        if abs(plane[2]) >= cos_tilt:
            best = plane if plane[2] > 0 else -plane
            break
        keep = np.ones(len(remaining), bool)
        keep[np.asarray(inliers, dtype=np.int64)] = False
        remaining = remaining[keep]
    if best is None:
        raise NoTableError(
            f"no horizontal plane (within {config.max_table_tilt_deg} deg of level) in the view; "
            "point the camera at the table or use the oracle segmenter"
        )
    # Coverage on the full cloud; least-squares refit on the sample's inliers.
    share = float((np.abs(points @ best[:3] + best[3]) < config.plane_distance).mean())
    if share < config.min_table_fraction:
        raise NoTableError(
            f"the largest level plane covers only {share:.0%} of the view (< "
            f"min_table_fraction={config.min_table_fraction:.0%}): the camera sees no table"
        )
    inl = sample[np.abs(sample @ best[:3] + best[3]) < config.plane_distance]
    centroid = inl.mean(axis=0)
    _, _, vt = np.linalg.svd(inl - centroid, full_matrices=False)
    normal = vt[-1] if vt[-1][2] > 0 else -vt[-1]
    return np.concatenate([normal, [-normal @ centroid]])


def describe(view: View, rows: np.ndarray, cols: np.ndarray, heights: np.ndarray,
             world: np.ndarray, config: ClassicalConfig, family: int | None = None) -> Segment | None:
    """Name the region of pixels (rows, cols): color from its pixels, shape class and size
    from its 3-D points (pixels without valid depth are left out)."""
    h = heights[rows, cols]
    ok = np.isfinite(h)
    if not ok.any():
        return None
    rows, cols, h = rows[ok], cols[ok], h[ok]
    pts = world[rows, cols]
    height, bottom = (float(x) for x in np.percentile(h, [95, 3]))
    extent = float(np.max(pts[:, :2].max(axis=0) - pts[:, :2].min(axis=0)))
    color = segment_color(view.rgb[rows, cols], family, config.colors)
    shape = shape_class(height, config.flat_height, config.tall_height)
    return Segment(rows=rows, cols=cols, image_shape=view.shape, color=color, shape=shape,
                   height=height, bottom=bottom, extent=extent, centroid=pts.mean(axis=0),
                   pixels=len(rows))


def ground_queries(names: Sequence[str]) -> list[ObjectQuery]:
    """Parse names; a name with neither a known color nor a known shape cannot be grounded."""
    queries = [parse_name(n) for n in names]
    bad = [q.name for q in queries if q.color is None and q.shape is None]
    if bad:
        raise ObjectNotFoundError(
            f"cannot ground {bad} without simulator labels: a name needs a color word "
            f"({', '.join(COLOR_NAMES)}) or a shape word ({', '.join(sorted(SHAPE_CLASS))}); "
            "use the oracle segmenter for other names", bad,
        )
    return queries


# Colors a name may also be matched to when no segment has its exact color: shading turns a
# white bottle gray and a shaded orange brown.
COMPATIBLE_COLORS = {
    "white": ("gray",), "gray": ("white", "black"), "black": ("gray",),
    "orange": ("brown",), "brown": ("orange",), "red": ("pink",), "pink": ("red",),
}


def match_segments(queries: Sequence[ObjectQuery], segments: Sequence[Segment],
                   config: ClassicalConfig) -> dict[str, np.ndarray]:
    """Give each query the largest unclaimed segment that fits it, in three passes.

    1. exact color, shape class from the name, resting on the table;
    2. exact or compatible color (:data:`COMPATIBLE_COLORS`), any shape, resting on the table;
    3. exact color, any shape, anywhere (an object held up in the air).

    Within a pass fully specified names choose first, so a bare "cube" cannot take the red
    cube's segment. Segments wider than ``max_extent`` are never matched.
    """
    used: set[int] = set()
    masks: dict[str, np.ndarray] = {}
    order = sorted(range(len(queries)),
                   key=lambda i: (queries[i].color is None) + (queries[i].shape is None))

    def fits(q: ObjectQuery, s: Segment, stage: int) -> bool:
        if s.extent > config.max_extent:
            return False
        if q.color is not None:
            ok = (q.color,) + (COMPATIBLE_COLORS.get(q.color, ()) if stage == 2 else ())
            if s.color not in ok:
                return False
        elif stage > 1:
            return False  # a shape-only name gets no relaxed match
        if stage == 1 and q.shape_class is not None and s.shape != q.shape_class:
            return False
        return stage == 3 or s.grounded(config)

    for stage in (1, 2, 3):
        for i in order:
            q = queries[i]
            if q.name in masks:
                continue
            free = [j for j, s in enumerate(segments) if j not in used and fits(q, s, stage)]
            if free:
                j = max(free, key=lambda j: segments[j].pixels)
                used.add(j)
                masks[q.name] = segments[j].mask
                if stage > 1:
                    s = segments[j]
                    logger.info("%r matched in relaxed pass %d to a %s %s segment", q.name, stage,
                                s.color, s.shape)
    for q in queries:
        if q.name not in masks:
            logger.debug("no segment fits %r among %s", q.name,
                         [(s.color, s.shape, round(s.height, 3), s.pixels) for s in segments])
    return masks


@register_segmenter("classical")
class ClassicalSegmenter(Segmenter):
    """Table-plane removal + per-color DBSCAN + color/shape naming; no simulator labels."""

    def __init__(self, config: SegmentConfig | None = None, *, geom_to_object=None,
                 workspace: np.ndarray | None = None, seed: int = 0):
        del geom_to_object  # not used: this segmenter works from pixels alone
        config = config or SegmentConfig(name="classical")
        self.config = config.classical
        self.seed = seed
        self.workspace = None if workspace is None else np.asarray(workspace, dtype=np.float64)

    def in_workspace(self, segment: Segment) -> bool:
        if self.workspace is None:
            return True
        c, b = segment.centroid, self.workspace
        return bool(np.all((c >= b[:, 0]) & (c <= b[:, 1])))

    def scene_geometry(self, view: View) -> tuple[np.ndarray, np.ndarray]:
        """(H, W, 3) world points and (H, W) heights above the fitted table (NaN if invalid)."""
        valid = view.require_depth()
        world = point_map(view.depth, view.K, view.T_world_cam, max_depth=view.max_depth)
        plane = fit_table(world[valid], self.config, self.seed)
        heights = np.full(view.shape, np.nan)
        heights[valid] = world[valid] @ plane[:3] + plane[3]
        return world, heights

    def proposals(self, view: View) -> list[Segment]:
        """Candidate object segments above the table, one per (color family, 3-D cluster)."""
        import open3d as o3d

        cfg = self.config
        world, heights = self.scene_geometry(view)
        with np.errstate(invalid="ignore"):
            above = (heights > cfg.min_height) & (heights < cfg.max_height)
            if self.workspace is not None:  # skip clustering what cannot count anyway
                b = self.workspace
                above &= (world[..., 0] >= b[0, 0] - cfg.max_extent) & (world[..., 0] <= b[0, 1] + cfg.max_extent)
                above &= (world[..., 1] >= b[1, 0] - cfg.max_extent) & (world[..., 1] <= b[1, 1] + cfg.max_extent)
        families = color_families(view.rgb, cfg.colors)
        segments = []
        for fam in range(len(FAMILIES)):
            sel = above & (families == fam)
            if sel.sum() < cfg.min_family_pixels:
                continue
            v, u = np.nonzero(sel)
            footprint = float(np.median(view.depth[v, u])) / view.K[0, 0]  # metres per pixel
            eps = max(cfg.dbscan_eps, cfg.dbscan_eps_pixels * footprint)
            pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(world[v, u]))
            labels = np.asarray(pcd.cluster_dbscan(eps, cfg.dbscan_min_points))
            for lab in range(int(labels.max(initial=-1)) + 1):
                pick = labels == lab
                seg = describe(view, v[pick], u[pick], heights, world, cfg, family=fam)
                if seg is not None and self.in_workspace(seg):
                    segments.append(seg)
        return segments

    def segment(self, view: View, names: Sequence[str]) -> dict[str, np.ndarray]:
        queries = ground_queries(names)
        return match_segments(queries, self.proposals(view), self.config)


# ---------------------------------------------------------------------------------------------
# learned (hook)


@register_segmenter("sam")
class SamSegmenter(Segmenter):
    """Segment Anything proposals, named like classical segments. Needs a local checkpoint.

    Install ``segment-anything`` (pip) and point ``segmentation.sam.checkpoint`` at the weights
    file that matches ``segmentation.sam.model_type``; nothing is downloaded.
    """

    def __init__(self, config: SegmentConfig | None = None, *, geom_to_object=None,
                 workspace: np.ndarray | None = None, seed: int = 0):
        del geom_to_object
        config = config or SegmentConfig(name="sam")
        sam_cfg = config.sam
        if not sam_cfg.checkpoint:
            raise CheckpointError(
                "segmenter 'sam' needs a local Segment Anything checkpoint: pass --set "
                "segmentation.sam.checkpoint=/path/to/sam_vit_b_01ec64.pth (with the matching "
                "segmentation.sam.model_type); nothing is downloaded. Use 'classical' to run "
                "without weights."
            )
        path = Path(sam_cfg.checkpoint).expanduser()
        if not path.is_file():
            raise CheckpointError(f"SAM checkpoint {str(path)!r} does not exist; check segmentation.sam.checkpoint")
        try:
            from segment_anything import SamAutomaticMaskGenerator, sam_model_registry
        except ImportError as exc:
            raise CheckpointError(
                "segmenter 'sam' needs the segment-anything package: pip install segment-anything"
            ) from exc
        model = sam_model_registry[sam_cfg.model_type](checkpoint=str(path)).to(sam_cfg.device)
        self.generator = SamAutomaticMaskGenerator(model, points_per_side=sam_cfg.points_per_side)
        self.classical = ClassicalSegmenter(config, workspace=workspace, seed=seed)

    def segment(self, view: View, names: Sequence[str]) -> dict[str, np.ndarray]:
        queries = ground_queries(names)
        world, heights = self.classical.scene_geometry(view)
        cfg = self.classical.config
        with np.errstate(invalid="ignore"):
            above = (heights > cfg.min_height) & (heights < cfg.max_height)
        segments = []
        for proposal in self.generator.generate(view.rgb):
            rows, cols = np.nonzero(np.asarray(proposal["segmentation"], bool) & above)
            seg = describe(view, rows, cols, heights, world, cfg)
            if seg is not None and self.classical.in_workspace(seg):
                segments.append(seg)
        return match_segments(queries, segments, cfg)

"""RGB-D frames -> labeled 3-D keypoints (VLS Appendix B.1): segment, back-project, features,
k-means, bounds filter, Mean-Shift merge, stable order.

``perceive(frames, cameras, config, objects=...)`` is pure: it takes renders and calibrations
and never touches a simulator. ``perceive_env(env, config)`` renders a ``TabletopEnv``'s
cameras and calls it. With several cameras (e.g. ``["front", "wrist"]``) each view is
segmented on its own, the object points of all views are fused, and pixels are reported in the
first camera, whose image is the one annotated for the VLM.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from threadpoolctl import ThreadpoolController

from perception.backproject import backproject_pixels, project
from perception.errors import EmptyDepthError, NoTableError, ObjectNotFoundError, PerceptionError
from perception.features import FeatureConfig, FeatureExtractor, keypoint_features, make_extractor
from perception.keypoints import (
    cluster_candidates,
    in_workspace,
    merge_close,
    object_box,
    stable_order,
)
from perception.segment import SegmentConfig, Segmenter, clean_masks, make_segmenter
from perception.view import View

logger = logging.getLogger(__name__)


@dataclass
class PerceptionConfig:
    """Everything perception needs; YAML presets in configs/perception*.yaml.

    workspace_bounds: [[x_lo, x_hi], [y_lo, y_hi], [z_lo, z_hi]] world metres; keypoints outside
    are dropped. None (default): the world's own box (``workspace_bounds`` of the world or env
    perceived), filled in by ``perceive_env`` and the episode runner. on_missing: "error" raises ObjectNotFoundError when a requested object gets no
    keypoint; "warn" logs it and lists it in ``Keypoints.missing``.
    """

    cameras: list[str] = field(default_factory=lambda: ["front"])
    width: int = 320
    height: int = 240
    max_depth: float = 3.0
    keypoints_per_object: int = 5      # k of the per-object k-means
    kmeans_n_init: int = 1             # k-means++ restarts (seeded)
    max_points_per_object: int = 1500
    merge_radius: float = 0.05
    centre_percentile: float = 2.0     # the object-centre box spans these point percentiles
    # the box the keypoints may lie in; None = the world's (for the tabletop: the table in front
    # of the robot, which keeps the robot's own base out of label-free segmentation)
    workspace_bounds: list[list[float]] | None = None
    threads: int = 1          # BLAS/OpenMP threads for k-means (1 is fastest at these sizes)
    on_missing: Literal["error", "warn"] = "error"
    seed: int = 0             # RANSAC, point subsampling and k-means
    segmentation: SegmentConfig = field(default_factory=SegmentConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)

    def __post_init__(self) -> None:
        if not self.cameras or len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"cameras must be a non-empty list of distinct names, got {self.cameras}")
        if self.width < 8 or self.height < 8:
            raise ValueError(f"width and height must be >= 8 pixels, got {self.width}x{self.height}")
        if self.max_depth <= 0:
            raise ValueError(f"max_depth must be > 0 metres, got {self.max_depth}")
        if self.keypoints_per_object < 1:
            raise ValueError(f"keypoints_per_object must be >= 1, got {self.keypoints_per_object}")
        if self.kmeans_n_init < 1:
            raise ValueError(f"kmeans_n_init must be >= 1, got {self.kmeans_n_init}")
        if self.max_points_per_object < 10:
            raise ValueError(f"max_points_per_object must be >= 10, got {self.max_points_per_object}")
        if not 0.0 <= self.centre_percentile < 50.0:
            raise ValueError(f"centre_percentile must be in [0, 50), got {self.centre_percentile}")
        if self.merge_radius < 0:
            raise ValueError(f"merge_radius must be >= 0 metres, got {self.merge_radius}")
        b = None if self.workspace_bounds is None else np.asarray(self.workspace_bounds, dtype=np.float64)
        if b is not None and (b.shape != (3, 2) or np.any(b[:, 0] >= b[:, 1])):
            raise ValueError(
                "workspace_bounds must be [[x_lo, x_hi], [y_lo, y_hi], [z_lo, z_hi]] with lo < hi, "
                f"got {self.workspace_bounds}"
            )
        if self.threads < 1:
            raise ValueError(f"threads must be >= 1, got {self.threads}")
        if self.on_missing not in ("error", "warn"):
            raise ValueError(f"on_missing must be 'error' or 'warn', got {self.on_missing!r}")


@dataclass
class Keypoints:
    """Perception result.

    xyz: (K, 3) world metres. labels: K object names. pixels: (K, 2) int (u, v) in ``camera``
    (may fall outside the image for a keypoint seen only by another camera). objects: {object
    name: MuJoCo body name} for the objects that got keypoints, in request order. centres:
    {object name: (3,) world metres} estimated centre of each object in ``objects``, inside the
    object where the keypoints sit on its seen surface; extents: {object name: (3,) metres}
    the size of the box around its seen points that centre is the middle of
    (``keypoints.object_box``). masks:
    {object name: (H, W) bool} in ``camera``. missing: {object name: reason} for requested
    objects without keypoints (only when on_missing="warn"). timings: seconds per stage.
    """

    xyz: np.ndarray
    labels: list[str]
    pixels: np.ndarray
    objects: dict[str, str]
    masks: dict[str, np.ndarray]
    camera: str
    centres: dict[str, np.ndarray] = field(default_factory=dict)
    extents: dict[str, np.ndarray] = field(default_factory=dict)
    missing: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.labels)

    def indices(self, name: str) -> list[int]:
        """Keypoint indices that belong to object ``name``."""
        return [i for i, lab in enumerate(self.labels) if lab == name]

    def to_json(self) -> dict[str, Any]:
        """The ``keypoints.json`` document (DESIGN.md)."""
        return {
            "keypoints": np.round(self.xyz, 6).tolist(),
            "labels": list(self.labels),
            "pixels": self.pixels.astype(int).tolist(),
            "objects": dict(self.objects),
            "centres": {n: np.round(c, 6).tolist() for n, c in self.centres.items()},
            "extents": {n: np.round(e, 6).tolist() for n, e in self.extents.items()},
        }


def _views(frames: Mapping[str, Mapping], cameras: Mapping[str, Any], max_depth: float) -> list[View]:
    if not frames:
        raise PerceptionError("perceive needs at least one camera frame")
    views = []
    for name, frame in frames.items():
        if name not in cameras:
            raise PerceptionError(f"frame {name!r} has no camera parameters; pass cameras[{name!r}]")
        cam = cameras[name]
        missing = [k for k in ("rgb", "depth") if k not in frame]
        if missing:
            raise PerceptionError(f"frame {name!r} lacks {missing}; render it with rgb and depth")
        views.append(View(name=name, rgb=frame["rgb"], depth=frame["depth"], seg=frame.get("seg"),
                          K=cam.K, T_world_cam=cam.T_world_cam, max_depth=max_depth))
    return views


def perceive(
    frames: Mapping[str, Mapping[str, np.ndarray]],
    cameras: Mapping[str, Any],
    config: PerceptionConfig | None = None,
    *,
    objects: Sequence[str] | Mapping[str, str],
    geom_to_object: Mapping[int, str] | None = None,
    segmenter: Segmenter | None = None,
    extractor: FeatureExtractor | None = None,
) -> Keypoints:
    """Frames of one or more cameras -> labeled keypoints of the requested objects.

    frames: {camera: {"rgb": (H, W, 3) uint8, "depth": (H, W) metres, "seg": (H, W) int32}} in
    the order the cameras should be used (the first is annotated). cameras: {camera: object
    with ``K`` (3, 3) and ``T_world_cam`` (4, 4)} (``env.camera``). objects: names to ground,
    or {name: body name}. geom_to_object: needed by the oracle segmenter. A prebuilt segmenter
    or feature extractor may be passed to skip building one per call.

    Raises EmptyDepthError (no valid depth in any camera), NoTableError (classical segmenter,
    no table seen by any camera), ObjectNotFoundError (unknown name, or an object without
    keypoints when on_missing="error").
    """
    cfg = config or PerceptionConfig()
    if cfg.workspace_bounds is None:
        raise PerceptionError("perception.workspace_bounds is null (the world's box) and nothing "
                              "filled it in; pass the box, or perceive through perceive_env / a run")
    with _thread_limit(cfg.threads):  # OpenMP/BLAS (k-means, Open3D) oversubscribe small jobs
        return _perceive(frames, cameras, cfg, objects, geom_to_object, segmenter, extractor)


_CONTROLLER: ThreadpoolController | None = None


def _thread_limit(n: int):
    """Context manager capping BLAS/OpenMP threads; the library scan is done once."""
    global _CONTROLLER
    if _CONTROLLER is None:
        import open3d  # noqa: F401  (load its OpenMP runtime before the scan)
        import sklearn.cluster  # noqa: F401

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=n)


def _perceive(frames, cameras, cfg: PerceptionConfig, objects, geom_to_object, segmenter,
              extractor) -> Keypoints:
    t0 = time.perf_counter()
    if isinstance(objects, str) or not isinstance(objects, (Mapping, Sequence)):
        raise PerceptionError(f"objects must be a list of names or a {{name: body}} mapping, got {objects!r}")
    if not isinstance(objects, Mapping) and len(set(objects)) != len(objects):
        raise PerceptionError(f"object names must be distinct, got {list(objects)}")
    bodies = dict(objects) if isinstance(objects, Mapping) else {n: n for n in objects}
    names = list(bodies)
    if not names:
        raise PerceptionError("perceive needs at least one object name")
    views = _views(frames, cameras, cfg.max_depth)
    bounds = np.asarray(cfg.workspace_bounds, dtype=np.float64)
    segmenter = segmenter or make_segmenter(cfg.segmentation, geom_to_object=geom_to_object,
                                            workspace=bounds, seed=cfg.seed)
    extractor = extractor or make_extractor(cfg.features)
    timings: dict[str, float] = {}

    # 1. segment each view; a view that cannot be used is skipped if another one works
    per_view: list[tuple[View, dict[str, np.ndarray]]] = []
    dropped: dict[str, str] = {}
    errors: list[PerceptionError] = []
    t = time.perf_counter()
    for view in views:
        try:
            valid = view.require_depth()
            raw_masks = segmenter.segment(view, names)
        except (EmptyDepthError, NoTableError) as exc:
            errors.append(exc)
            logger.warning("camera %r skipped: %s", view.name, exc)
            continue
        kept, why = clean_masks(raw_masks, valid, cfg.segmentation)
        for n, reason in why.items():
            dropped.setdefault(n, f"{view.name}: {reason}")
        per_view.append((view, kept))
    if not per_view:
        raise errors[0]
    timings["segment"] = time.perf_counter() - t

    # 2. per object: fused points, features, k-means candidates, bounds, merge
    rng = np.random.default_rng(cfg.seed)
    xyz_all, obj_all = [], []
    centres: dict[str, np.ndarray] = {}
    extents: dict[str, np.ndarray] = {}
    missing: dict[str, str] = {}
    timings["features"] = timings["keypoints"] = 0.0
    for oi, name in enumerate(names):
        if not any(name in m for _, m in per_view):
            missing[name] = dropped.get(name, "not visible in any camera")
            continue
        t = time.perf_counter()
        points, feats = _object_features(name, per_view, cfg, rng, extractor)
        timings["features"] += time.perf_counter() - t
        t = time.perf_counter()
        cand = points[cluster_candidates(feats, cfg.keypoints_per_object, cfg.seed,
                                         cfg.kmeans_n_init)]
        cand = cand[in_workspace(cand, bounds)]
        if len(cand):
            cand = cand[merge_close(cand, cfg.merge_radius)]
            xyz_all.append(cand)
            obj_all.append(np.full(len(cand), oi))
            centres[name], extents[name] = object_box(points, cfg.centre_percentile)
        else:
            missing[name] = "all its keypoint candidates lie outside workspace_bounds"
        timings["keypoints"] += time.perf_counter() - t

    if missing and cfg.on_missing == "error":
        detail = "; ".join(f"{n!r}: {r}" for n, r in missing.items())
        raise ObjectNotFoundError(
            f"no keypoints for {list(missing)} ({detail}); set on_missing=warn to continue without them",
            list(missing),
        )
    for n, r in missing.items():
        logger.warning("object %r has no keypoints: %s", n, r)

    xyz = np.concatenate(xyz_all) if xyz_all else np.zeros((0, 3))
    obj = np.concatenate(obj_all) if obj_all else np.zeros(0, dtype=np.int64)
    order = stable_order(xyz, obj)
    xyz, obj = xyz[order], obj[order]
    main = views[0]
    uv = project(xyz, main.K, main.T_world_cam) if len(xyz) else np.zeros((0, 2))
    pixels = np.where(np.isfinite(uv), np.rint(uv), -1).astype(np.int64)
    main_masks = next((m for v, m in per_view if v is main), {})
    found = {names[i] for i in obj.tolist()}
    timings["total"] = time.perf_counter() - t0
    return Keypoints(
        xyz=xyz, labels=[names[i] for i in obj.tolist()], pixels=pixels,
        objects={n: bodies[n] for n in names if n in found},
        centres={n: centres[n] for n in names if n in found},
        extents={n: extents[n] for n in names if n in found},
        masks={n: main_masks[n] for n in names if n in main_masks},
        camera=main.name, missing=missing, timings=timings,
    )


def _object_features(
    name: str, per_view: list[tuple[View, dict[str, np.ndarray]]], cfg: PerceptionConfig,
    rng: np.random.Generator, extractor: FeatureExtractor,
) -> tuple[np.ndarray, np.ndarray]:
    """Fused (N, 3) points of one object over all views (at most max_points_per_object, shared
    between views by mask size) and their (N, 6) keypoint features."""
    total = sum(int(m[name].sum()) for _, m in per_view if name in m)
    pts, raws = [], []
    for view, masks in per_view:
        if name not in masks:
            continue
        v, u = np.nonzero(masks[name])
        share = max(1, round(cfg.max_points_per_object * len(v) / total))
        if len(v) > share:
            pick = np.sort(rng.choice(len(v), share, replace=False))
            v, u = v[pick], u[pick]
        pix = np.stack([u, v], axis=1)
        p = backproject_pixels(view.depth, view.K, view.T_world_cam, pix)
        pts.append(p)
        raws.append(extractor.raw(view, pix, p))
    points = np.concatenate(pts)
    return points, keypoint_features(np.concatenate(raws), points)


def render_views(env: Any, config: PerceptionConfig) -> tuple[dict[str, dict], dict[str, Any]]:
    """Render ``config.cameras`` of a TabletopEnv: ({camera: render dict}, {camera: params})."""
    frames, cameras = {}, {}
    for cam in config.cameras:
        frames[cam] = env.render(camera=cam, width=config.width, height=config.height)
        cameras[cam] = env.camera(cam, config.width, config.height)
    return frames, cameras


def with_workspace(cfg: PerceptionConfig, box) -> PerceptionConfig:
    """``cfg`` with ``workspace_bounds`` set to ``box`` (the world's) where it is None."""
    if cfg.workspace_bounds is not None:
        return cfg
    return replace(cfg, workspace_bounds=[[float(v) for v in row] for row in box])


def perceive_env(
    env: Any,
    config: PerceptionConfig | None = None,
    *,
    objects: Sequence[str] | Mapping[str, str] | None = None,
    segmenter: Segmenter | None = None,
    extractor: FeatureExtractor | None = None,
) -> tuple[Keypoints, dict[str, dict]]:
    """Render a TabletopEnv's cameras and perceive its objects (default: all of ``env.objects``),
    in the env's ``workspace_bounds`` unless ``config`` names a box.

    Returns (keypoints, frames); ``frames[keypoints.camera]["rgb"]`` is the image to annotate.
    """
    cfg = with_workspace(config or PerceptionConfig(), env.workspace_bounds)
    frames, cameras = render_views(env, cfg)
    if objects is None:
        objects = dict(env.objects)
    elif not isinstance(objects, Mapping):
        unknown = [n for n in objects if n not in env.objects]
        if unknown:
            raise ObjectNotFoundError(
                f"no object named {unknown} in this scene; its objects are {sorted(env.objects)}", unknown
            )
        objects = {n: env.objects[n] for n in objects}
    kp = perceive(frames, cameras, cfg, objects=objects, geom_to_object=env.geom_to_object,
                  segmenter=segmenter, extractor=extractor)
    return kp, frames

"""Per-object point features for keypoint clustering (VLS Appendix B.1, after ReKep).

For each object's points the raw appearance features are reduced by PCA to 3 components,
min-max normalized to [0, 1], and concatenated with the min-max normalized xyz, giving the
(N, 6) representation that k-means clusters.

Raw features come from a registered extractor:

- ``color_normal`` (default, weights-free): CIE Lab color (OpenCV) and the surface normal
  (Open3D, oriented toward the camera) of each point.
- ``dinov2``: dense DINOv2 patch features from a local Hugging Face checkpoint folder, bilinearly
  upsampled to the image and read at each point's pixel. Nothing is downloaded.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from perception.errors import CheckpointError
from perception.view import View

logger = logging.getLogger(__name__)

EXTRACTORS: dict[str, Callable[..., FeatureExtractor]] = {}


def register_extractor(name: str):
    def wrap(cls):
        EXTRACTORS[name] = cls
        return cls

    return wrap


@dataclass
class FeatureConfig:
    """Which raw features, and the normal-estimation neighbourhood (metres)."""

    name: str = "color_normal"
    normal_radius: float = 0.015
    normal_max_nn: int = 20
    dinov2_checkpoint: str | None = None   # a local folder with config.json + weights
    device: str = "cpu"

    def __post_init__(self) -> None:
        if self.name not in EXTRACTORS:
            raise ValueError(f"unknown feature extractor {self.name!r}; choose from {sorted(EXTRACTORS)}")
        if self.normal_radius <= 0 or self.normal_max_nn < 3:
            raise ValueError("features.normal_radius must be > 0 and features.normal_max_nn >= 3")


def estimate_normals(points: np.ndarray, viewpoint: np.ndarray, radius: float, max_nn: int) -> np.ndarray:
    """Unit surface normals (N, 3) of points (N, 3), oriented toward ``viewpoint`` (3,)."""
    import open3d as o3d

    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3:
        d = np.asarray(viewpoint, dtype=np.float64) - points
        return d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    pcd.orient_normals_towards_camera_location(np.asarray(viewpoint, dtype=np.float64))
    return np.asarray(pcd.normals)


def rgb_to_lab(rgb: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 RGB -> (N, 3) float Lab with L in [0, 100], a and b in about [-128, 127]."""
    rgb = np.ascontiguousarray(np.asarray(rgb, dtype=np.uint8).reshape(-1, 1, 3))
    lab = cv2.cvtColor(rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2LAB)
    return lab.reshape(-1, 3).astype(np.float64)


def minmax(x: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """Column-wise min-max scaling to [0, 1]; a (near-)constant column becomes 0."""
    x = np.asarray(x, dtype=np.float64)
    if len(x) == 0:
        return x.copy()
    lo, span = x.min(axis=0), np.ptp(x, axis=0)
    return np.where(span > eps, (x - lo) / np.where(span > eps, span, 1.0), 0.0)


def pca(x: np.ndarray, n_components: int = 3) -> np.ndarray:
    """Project (N, C) rows on their top principal components -> (N, n_components).

    Missing components (C or N too small) are zero columns, so the output width is fixed.
    Signs are made deterministic (largest-magnitude loading positive).
    """
    x = np.asarray(x, dtype=np.float64)
    out = np.zeros((len(x), n_components))
    if len(x) < 2:
        return out
    centred = x - x.mean(axis=0)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    m = min(n_components, vt.shape[0])
    comps = vt[:m]
    signs = np.sign(comps[np.arange(m), np.abs(comps).argmax(axis=1)])
    comps = comps * np.where(signs == 0, 1.0, signs)[:, None]
    out[:, :m] = centred @ comps.T
    out[:, :m][:, s[:m] < 1e-9] = 0.0
    return out


def keypoint_features(raw: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    """(N, C) raw features + (N, 3) points -> (N, 6): minmax(PCA_3(raw)) ++ minmax(xyz)."""
    return np.concatenate([minmax(pca(raw, 3)), minmax(xyz)], axis=1)


class FeatureExtractor:
    """Interface: raw (N, C) features of one view's points (pixels (N, 2) int u, v)."""

    def raw(self, view: View, pixels: np.ndarray, points: np.ndarray) -> np.ndarray:
        raise NotImplementedError


@register_extractor("color_normal")
class ColorNormalFeatures(FeatureExtractor):
    """Lab color (scaled to about unit range) and the camera-facing surface normal."""

    def __init__(self, config: FeatureConfig):
        self.config = config

    def raw(self, view: View, pixels: np.ndarray, points: np.ndarray) -> np.ndarray:
        lab = rgb_to_lab(view.rgb[pixels[:, 1], pixels[:, 0]]) / np.array([100.0, 128.0, 128.0])
        normals = estimate_normals(points, view.T_world_cam[:3, 3], self.config.normal_radius,
                                   self.config.normal_max_nn)
        return np.concatenate([lab, normals], axis=1)


@register_extractor("dinov2")
class DinoV2Features(FeatureExtractor):
    """Dense DINOv2 features from a local Hugging Face model folder (``transformers`` needed)."""

    patch = 14

    def __init__(self, config: FeatureConfig):
        path = config.dinov2_checkpoint
        if not path:
            raise CheckpointError(
                "features 'dinov2' need a local checkpoint folder: pass --set "
                "features.dinov2_checkpoint=/path/to/dinov2-small (a Hugging Face folder with "
                "config.json and weights); nothing is downloaded. The default 'color_normal' "
                "needs no weights."
            )
        folder = Path(path).expanduser()
        if not (folder / "config.json").is_file():
            raise CheckpointError(f"{str(folder)!r} is not a model folder (no config.json); check features.dinov2_checkpoint")
        try:
            import torch
            from transformers import AutoModel
        except ImportError as exc:
            raise CheckpointError("features 'dinov2' need transformers: pip install transformers") from exc
        self.torch = torch
        self.device = torch.device(config.device)
        self.model = AutoModel.from_pretrained(str(folder), local_files_only=True).to(self.device).eval()
        self._cache: tuple[View, np.ndarray] | None = None

    def dense(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W, 3) uint8 -> (H, W, C) float32 features, bilinearly upsampled."""
        torch = self.torch
        h, w = rgb.shape[:2]
        gh, gw = max(1, round(h / self.patch)), max(1, round(w / self.patch))
        img = cv2.resize(rgb, (gw * self.patch, gh * self.patch), interpolation=cv2.INTER_LINEAR)
        mean, std = np.array([0.485, 0.456, 0.406]), np.array([0.229, 0.224, 0.225])
        x = torch.from_numpy(((img / 255.0 - mean) / std).astype(np.float32)).permute(2, 0, 1)[None]
        with torch.no_grad():
            tokens = self.model(pixel_values=x.to(self.device)).last_hidden_state[:, 1:]
            grid = tokens.reshape(1, gh, gw, -1).permute(0, 3, 1, 2)
            up = torch.nn.functional.interpolate(grid, size=(h, w), mode="bilinear", align_corners=False)
        return up[0].permute(1, 2, 0).cpu().numpy()

    def raw(self, view: View, pixels: np.ndarray, points: np.ndarray) -> np.ndarray:
        if self._cache is None or self._cache[0] is not view:
            self._cache = (view, self.dense(view.rgb))
        return self._cache[1][pixels[:, 1], pixels[:, 0]].astype(np.float64)


def make_extractor(config: FeatureConfig) -> FeatureExtractor:
    if config.name not in EXTRACTORS:
        raise ValueError(f"unknown feature extractor {config.name!r}; choose from {sorted(EXTRACTORS)}")
    return EXTRACTORS[config.name](config)

"""One camera's observation bundled with its calibration: what every perception stage reads."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.backproject import valid_depth
from perception.errors import EmptyDepthError, PerceptionError


@dataclass
class View:
    """A rendered RGB-D(-seg) frame from one camera.

    rgb: (H, W, 3) uint8. depth: (H, W) float z-depth, metres (invalid pixels follow the rule
    in :mod:`perception.backproject`). seg: (H, W) int32 geom id per pixel, -1 for none, or None
    when the source has no segmentation render. K: (3, 3). T_world_cam: (4, 4) OpenCV camera
    to world. max_depth: pixels farther than this count as background.
    """

    name: str
    rgb: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray
    seg: np.ndarray | None = None
    max_depth: float = np.inf

    def __post_init__(self) -> None:
        self.depth = np.asarray(self.depth)
        self.rgb = np.asarray(self.rgb)
        if self.depth.size == 0:
            raise EmptyDepthError(
                f"camera {self.name!r}: the depth image is empty (shape {self.depth.shape}); "
                "render with width and height > 0"
            )
        if self.depth.ndim != 2:
            raise PerceptionError(
                f"camera {self.name!r}: depth must be (H, W), got shape {self.depth.shape}"
            )
        h, w = self.depth.shape
        if self.rgb.shape != (h, w, 3) or self.rgb.dtype != np.uint8:
            raise PerceptionError(
                f"camera {self.name!r}: rgb must be ({h}, {w}, 3) uint8 like the depth, got "
                f"{self.rgb.shape} {self.rgb.dtype}"
            )
        if self.seg is not None:
            self.seg = np.asarray(self.seg)
            if self.seg.shape != (h, w):
                raise PerceptionError(
                    f"camera {self.name!r}: seg shape {self.seg.shape} differs from depth {(h, w)}"
                )
        self.K = np.asarray(self.K, dtype=np.float64)
        self.T_world_cam = np.asarray(self.T_world_cam, dtype=np.float64)

    @property
    def shape(self) -> tuple[int, int]:
        return self.depth.shape

    def valid(self) -> np.ndarray:
        """(H, W) bool: pixels with usable depth."""
        return valid_depth(self.depth, self.max_depth)

    def require_depth(self) -> np.ndarray:
        """The valid mask, raising :class:`EmptyDepthError` when no pixel is valid."""
        valid = self.valid()
        if not valid.any():
            bad = self.depth[~np.isfinite(self.depth)].size
            raise EmptyDepthError(
                f"camera {self.name!r}: no valid depth pixel ({bad} of {self.depth.size} are NaN "
                f"or inf, the rest are <= 0 or beyond max_depth={self.max_depth} m); check that the "
                "camera looks at the scene and that depth rendering is enabled"
            )
        return valid

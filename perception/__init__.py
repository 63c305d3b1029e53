"""Perception: RGB-D renders -> labeled 3-D keypoints and the annotated image a VLM is shown.

``perceive(frames, cameras, config, objects=...)`` runs the VLS Appendix B.1 pipeline (after
ReKep): segmentation (oracle / classical / SAM hook), back-projection, per-object features,
k-means keypoints, workspace filter, Mean-Shift merge, stable ordering. It knows nothing of
policies or rewards.
"""

from perception.annotate import annotate, save_png
from perception.backproject import backproject, fuse, project
from perception.errors import (
    CheckpointError,
    EmptyDepthError,
    NoTableError,
    ObjectNotFoundError,
    PerceptionError,
)
from perception.pipeline import Keypoints, PerceptionConfig, perceive, perceive_env, render_views
from perception.segment import SEGMENTERS, register_segmenter

__all__ = [
    "CheckpointError", "EmptyDepthError", "Keypoints", "NoTableError", "ObjectNotFoundError",
    "PerceptionConfig", "PerceptionError", "SEGMENTERS", "annotate", "backproject", "fuse",
    "perceive", "perceive_env", "project", "register_segmenter", "render_views", "save_png",
]

"""Episode videos: the front camera with keypoints, the selected EE trajectory and the stage drawn on.

``draw_overlay`` is pure (image + camera parameters + world points -> image); ``EpisodeVideo``
collects frames and writes an H.264 MP4 through imageio-ffmpeg (its bundled ffmpeg binary, no
system install needed).
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from perception.backproject import project

logger = logging.getLogger(__name__)

KEYPOINT_COLOR = (255, 255, 255)
TRAJ_COLOR = (255, 140, 0)  # RGB orange: the chunk being executed
TEXT_COLOR = (255, 255, 255)


def draw_overlay(
    rgb: np.ndarray,
    K: np.ndarray,
    T_world_cam: np.ndarray,
    *,
    keypoints: np.ndarray | None = None,
    trajectory: np.ndarray | None = None,
    lines: Sequence[str] = (),
    scale: int = 2,
) -> np.ndarray:
    """Draw on a copy of ``rgb (H, W, 3) uint8``, upscaled by ``scale``.

    keypoints: ``(K, 3)`` world points, drawn as numbered circles. trajectory: ``(T, 3)`` world
    EE positions of the chosen chunk, drawn as a polyline with a dot per step. lines: text
    (stage, step, reward) in the top-left corner. Returns ``(H*scale, W*scale, 3) uint8``.
    """
    img = np.ascontiguousarray(rgb, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got {img.shape}")
    if scale != 1:
        img = cv2.resize(img, (img.shape[1] * scale, img.shape[0] * scale), interpolation=cv2.INTER_LINEAR)

    def px(uv: np.ndarray) -> list[tuple[int, int] | None]:
        return [None if not np.all(np.isfinite(p)) else (int(round((p[0] + 0.5) * scale - 0.5)),
                                                          int(round((p[1] + 0.5) * scale - 0.5))) for p in uv]

    if trajectory is not None and len(trajectory):
        pts = [p for p in px(project(trajectory, K, T_world_cam)) if p is not None]
        if len(pts) > 1:
            cv2.polylines(img, [np.array(pts, np.int32)], False, TRAJ_COLOR, 2, cv2.LINE_AA)
        for p in pts:
            cv2.circle(img, p, 2 * scale // 2 + 1, TRAJ_COLOR, -1, cv2.LINE_AA)
    if keypoints is not None and len(keypoints):
        for i, p in enumerate(px(project(keypoints, K, T_world_cam))):
            if p is None:
                continue
            cv2.circle(img, p, 3 * scale, KEYPOINT_COLOR, 1, cv2.LINE_AA)
            cv2.putText(img, str(i), (p[0] + 3 * scale, p[1] - 2 * scale), cv2.FONT_HERSHEY_SIMPLEX,
                        0.3 * scale, KEYPOINT_COLOR, 1, cv2.LINE_AA)
    for j, text in enumerate(lines):
        org = (6, 16 * scale // 2 + 6 + j * 12 * scale // 2 * 2)
        # a dark halo from 1-px shifted copies: a thicker stroke would not do, as OpenCV's font
        # engine spaces a thicker weight wider and the two strings drift apart along the line
        for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            cv2.putText(img, text, (org[0] + dx, org[1] + dy), cv2.FONT_HERSHEY_SIMPLEX, 0.35 * scale,
                        (0, 0, 0), 1, cv2.LINE_AA)
        cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.35 * scale, TEXT_COLOR, 1, cv2.LINE_AA)
    return img


class EpisodeVideo:
    """Frames of one episode -> an MP4 at the control rate."""

    def __init__(self, fps: float = 10.0) -> None:
        if fps <= 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.fps = fps
        self.frames: list[np.ndarray] = []

    def add(self, frame: np.ndarray) -> None:
        self.frames.append(np.ascontiguousarray(frame, dtype=np.uint8))

    def __len__(self) -> int:
        return len(self.frames)

    def save(self, path: str | Path) -> Path | None:
        """Write the MP4 (H.264, yuv420p); returns the path, or None when there are no frames."""
        if not self.frames:
            logger.warning("no frames to write to %s", path)
            return None
        import imageio.v2 as imageio

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        h, w = self.frames[0].shape[:2]
        # H.264 in yuv420p needs even sizes; pad by one pixel rather than resample
        ph, pw = h + h % 2, w + w % 2
        tmp = path.parent / f".{path.stem}.tmp{path.suffix}"
        writer = imageio.get_writer(tmp, fps=self.fps, codec="libx264", quality=7, macro_block_size=1,
                                    pixelformat="yuv420p", ffmpeg_log_level="error")
        try:
            for f in self.frames:
                if f.shape[:2] != (ph, pw):
                    f = np.pad(f, ((0, ph - f.shape[0]), (0, pw - f.shape[1]), (0, 0)))
                writer.append_data(f)
        finally:
            writer.close()
        tmp.replace(path)
        return path

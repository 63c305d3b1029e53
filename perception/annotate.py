"""The image a VLM is shown: the RGB frame with a numbered marker on every keypoint.

Markers are white discs with a black rim and the keypoint index (0-based, the row of the
``keypoints`` array) in black; where discs overlap, later indices are drawn on top. Optional
mask outlines tint each object's region boundary, and with ``labels`` a legend strip below the
image maps index ranges to object names ("0-3 red cube").

Small renders are upscaled before drawing so the numbers stay legible: the image returned is
``annotation_scale(W)`` times the render. ``image_pixels`` maps render pixels to the returned
image's pixels (the marker centres), so coordinates written beside a PNG match that PNG.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import cv2
import numpy as np

_OUTLINE_COLORS = [(255, 200, 0), (0, 220, 255), (255, 80, 255), (120, 255, 120), (255, 140, 60)]


def annotation_scale(width: int, scale: float | None = None) -> float:
    """The upscaling ``annotate`` applies to a render ``width`` pixels wide (~640 px wide)."""
    return scale if scale is not None else max(1.0, 640.0 / width)


def image_pixels(pixels: np.ndarray, scale: float) -> np.ndarray:
    """(K, 2) render pixels (u, v) -> (K, 2) int pixels of the annotated image (marker centres)."""
    uv = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    return np.round((uv + 0.5) * scale - 0.5).astype(int)


def legend_entries(labels: list[str]) -> list[tuple[str, str]]:
    """Keypoint labels -> ``[("0-3", "red cube"), ("4", "plate"), ...]``: runs of equal labels."""
    entries: list[tuple[str, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            span = f"{start}" if i - 1 == start else f"{start}-{i - 1}"
            entries.append((span, labels[start]))
            start = i
    return entries


def annotate(
    rgb: np.ndarray,
    pixels: np.ndarray,
    *,
    masks: Mapping[str, np.ndarray] | None = None,
    scale: float | None = None,
    labels: list[str] | None = None,
) -> np.ndarray:
    """Draw numbered keypoint markers on a copy of ``rgb``.

    rgb: (H, W, 3) uint8. pixels: (K, 2) int (u, v); markers outside the image are skipped.
    masks: optional {name: (H, W) bool} whose outlines are drawn first. scale: image upscaling
    factor before drawing, so numbers stay legible on small renders (default: up to ~640 px
    wide, ``annotation_scale``). labels: optional (K,) object name per keypoint; adds a legend
    strip below the image (the image area above it is unchanged). Returns (H*s [+ legend],
    W*s, 3) uint8 RGB.
    """
    img = np.ascontiguousarray(np.asarray(rgb, dtype=np.uint8))
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got shape {img.shape}")
    h, w = img.shape[:2]
    s = annotation_scale(w, scale)
    if s != 1.0:
        img = cv2.resize(img, (round(w * s), round(h * s)), interpolation=cv2.INTER_NEAREST)
    out = img.copy()
    for i, mask in enumerate((masks or {}).values()):
        m = np.asarray(mask, np.uint8)
        if s != 1.0:
            m = cv2.resize(m, (out.shape[1], out.shape[0]), interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(out, contours, -1, _OUTLINE_COLORS[i % len(_OUTLINE_COLORS)], 1, cv2.LINE_AA)
    pixels = np.asarray(pixels).reshape(-1, 2)
    radius = max(7, round(0.015 * out.shape[1]))
    font_scale = radius / 20.0
    for idx, (u, v) in enumerate(pixels.tolist()):
        if not (0 <= u < w and 0 <= v < h):
            continue
        c = tuple(int(x) for x in image_pixels(np.array([[u, v]]), s)[0])
        cv2.circle(out, c, radius, (255, 255, 255), -1, cv2.LINE_AA)
        cv2.circle(out, c, radius, (0, 0, 0), max(1, radius // 8), cv2.LINE_AA)
        text = str(idx)
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, font_scale, 1)
        if tw > 1.6 * radius:  # two or more digits: shrink to fit the disc
            font_scale_i = font_scale * 1.6 * radius / tw
            (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, font_scale_i, 1)
        else:
            font_scale_i = font_scale
        org = (c[0] - tw // 2, c[1] + th // 2)
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, font_scale_i, (0, 0, 0),
                    max(1, round(font_scale_i * 2)), cv2.LINE_AA)
    if labels is not None:
        if len(labels) != len(pixels):
            raise ValueError(f"labels has {len(labels)} entries for {len(pixels)} keypoints")
        out = np.concatenate([out, _legend(legend_entries(list(labels)), out.shape[1])], axis=0)
    return out


def _legend(entries: list[tuple[str, str]], width: int) -> np.ndarray:
    """A white strip, one "index range  object" line per entry, in columns that fit ``width``."""
    font, fs, thick = cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1
    line_h = 18
    texts = [f"{span}: {name}" for span, name in entries] or ["no keypoints"]
    col_w = max(cv2.getTextSize(t, font, fs, thick)[0][0] for t in texts) + 16
    cols = max(1, width // col_w)
    rows = -(-len(texts) // cols)
    strip = np.full((rows * line_h + 8, width, 3), 255, np.uint8)
    for i, t in enumerate(texts):
        r, c = i % rows, i // rows
        cv2.putText(strip, t, (8 + c * col_w, 4 + (r + 1) * line_h - 5), font, fs, (0, 0, 0), thick,
                    cv2.LINE_AA)
    return strip


def save_png(rgb: np.ndarray, path: str | Path) -> Path:
    """Write an (H, W, 3) uint8 RGB image as PNG; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(np.asarray(rgb, np.uint8), cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")
    return path

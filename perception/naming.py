"""Names for colors and shapes: pixel color families, segment color names, object-name parsing.

This is what lets a segmenter without simulator labels ground a name like ``"red cube"``:
the name is parsed into a color word and a shape word (:func:`parse_name`), image segments are
described by a color name and a shape class (:func:`segment_color`, :func:`shape_class`), and
names are matched to segments.

Color naming works in OpenCV's HSV space (H in 0..179, S and V in 0..255) in two steps:

1. every pixel gets a *family* (:func:`color_families`): a hue band for saturated pixels, or
   ``achromatic`` for grey-ish ones. Families are coarse on purpose so that a cube's lit and
   shaded faces share one family and cluster together.
2. every segment gets a *name* (:func:`segment_color`) from robust statistics of its pixels,
   which splits families into the named colors: orange into orange and brown, red into red and
   (pale) pink, the achromatic family into white, gray and black.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import cv2
import numpy as np

# Pixel families, in index order.
FAMILIES = ("red", "orange", "yellow", "green", "cyan", "blue", "purple", "pink", "achromatic")
ACHROMATIC = FAMILIES.index("achromatic")

# Upper hue bound (exclusive, OpenCV units 0..179) of each chromatic family, in hue order;
# hues from the last bound to 180 wrap back to red.
_HUE_BANDS = (
    (6, "red"), (20, "orange"), (35, "yellow"), (82, "green"), (98, "cyan"), (128, "blue"),
    (155, "purple"), (172, "pink"), (180, "red"),
)

# Named colors a query may use, each with the pixel family it is found in.
COLOR_FAMILY = {
    "red": "red", "pink": "red", "brown": "orange",
    "orange": "orange", "yellow": "yellow", "green": "green", "cyan": "cyan", "blue": "blue",
    "purple": "purple", "white": "achromatic", "gray": "achromatic", "black": "achromatic",
}
# Hot pink / magenta hues have a family of their own but are still called pink.
_FAMILY_DEFAULT_NAME = {"pink": "pink", "achromatic": "gray"}
COLOR_SYNONYMS = {
    "grey": "gray", "violet": "purple", "magenta": "pink", "crimson": "red", "navy": "blue",
    "lime": "green", "teal": "cyan", "gold": "yellow", "silver": "gray",
}
COLOR_NAMES = tuple(sorted(COLOR_FAMILY))

# Shape words -> shape class (by height above the table) used as a hint when naming segments.
SHAPE_CLASS = {
    "plate": "flat", "dish": "flat", "tray": "flat", "saucer": "flat", "coaster": "flat",
    "mat": "flat", "pad": "flat", "disk": "flat", "disc": "flat",
    "cube": "compact", "block": "compact", "box": "compact", "brick": "compact",
    "ball": "compact", "sphere": "compact", "bowl": "compact",
    "mug": "tall", "cup": "tall", "can": "tall", "bottle": "tall", "cone": "tall",
    "jar": "tall", "glass": "tall", "vase": "tall", "cylinder": "tall",
}
SHAPE_CLASSES = ("flat", "compact", "tall")


@dataclass(frozen=True)
class ColorThresholds:
    """HSV thresholds (OpenCV units 0..255 for S and V) used by pixel and segment naming."""

    min_value: int = 35          # darker pixels have no reliable hue: achromatic (black)
    min_saturation: int = 60     # less saturated pixels are achromatic
    pink_saturation: int = 150   # a red-family segment this pale (median S) and bright is pink
    pink_value: int = 150
    brown_value: int = 190       # an orange-family segment whose lit pixels stay darker is brown
    white_value: int = 185       # achromatic segment whose lit pixels exceed this is white
    black_value: int = 60        # ... and below this is black


@dataclass(frozen=True)
class ObjectQuery:
    """A parsed object name: ``"red cube"`` -> color "red", shape "cube", shape class "compact"."""

    name: str
    color: str | None
    shape: str | None

    @property
    def shape_class(self) -> str | None:
        return SHAPE_CLASS.get(self.shape) if self.shape else None


def parse_name(name: str) -> ObjectQuery:
    """Split an object name into its known color and shape words (either may be missing).

    ``"Red Cube"`` -> ObjectQuery("Red Cube", "red", "cube"); synonyms (grey, violet …) map to
    the canonical names in :data:`COLOR_NAMES`; plural shapes (``"plates"``) are singularised.
    """
    words = re.findall(r"[a-z]+", name.lower())
    color = shape = None
    for word in words:
        word = COLOR_SYNONYMS.get(word, word)
        if color is None and word in COLOR_FAMILY:
            color = word
            continue
        singular = word[:-1] if word.endswith("s") and word[:-1] in SHAPE_CLASS else word
        if shape is None and singular in SHAPE_CLASS:
            shape = singular
    return ObjectQuery(name=name, color=color, shape=shape)


def rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) uint8 RGB -> (..., 3) uint8 HSV in OpenCV units."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    flat = rgb.reshape(-1, 1, 3)
    return cv2.cvtColor(flat, cv2.COLOR_RGB2HSV).reshape(rgb.shape)


def color_families(rgb: np.ndarray, thresholds: ColorThresholds | None = None) -> np.ndarray:
    """Per-pixel color family index into :data:`FAMILIES`.

    rgb: (H, W, 3) or (N, 3) uint8. Returns int8 array of the leading shape.
    """
    th = thresholds or ColorThresholds()
    hsv = rgb_to_hsv(rgb).astype(np.int16)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    out = np.full(h.shape, -1, dtype=np.int8)
    lower = 0
    for upper, family in _HUE_BANDS:
        out[(h >= lower) & (h < upper)] = FAMILIES.index(family)
        lower = upper
    out[(s < th.min_saturation) | (v < th.min_value)] = ACHROMATIC
    return out


def segment_color(
    rgb_pixels: np.ndarray, family: int | None = None, thresholds: ColorThresholds | None = None,
) -> str:
    """Color name of a segment from its (N, 3) uint8 RGB pixels.

    family: the segment's pixel family index (computed from the pixels' majority if None).
    Lightness decisions use the 90th percentile of V (the lit faces), so shading on a cube's
    side faces does not turn red into brown or white into gray.
    """
    th = thresholds or ColorThresholds()
    pixels = np.asarray(rgb_pixels, dtype=np.uint8).reshape(-1, 3)
    if len(pixels) == 0:
        raise ValueError("segment_color needs at least one pixel")
    if family is None:
        family = int(np.bincount(color_families(pixels, th), minlength=len(FAMILIES)).argmax())
    hsv = rgb_to_hsv(pixels).astype(np.float64)
    s_med = float(np.median(hsv[:, 1]))
    v_lit = float(np.percentile(hsv[:, 2], 90))
    name = FAMILIES[family]
    if name == "achromatic":
        if v_lit >= th.white_value:
            return "white"
        return "black" if v_lit < th.black_value else "gray"
    if name == "orange" and v_lit < th.brown_value:
        return "brown"
    if name == "red" and s_med < th.pink_saturation and v_lit >= th.pink_value:
        return "pink"
    return _FAMILY_DEFAULT_NAME.get(name, name)


def shape_class(height: float, flat_height: float, tall_height: float) -> str:
    """Shape class from how high (metres) a segment rises above the table: ``"flat"`` below
    ``flat_height`` (plates), ``"tall"`` from ``tall_height`` on (mugs, cans, bottles), else
    ``"compact"`` (cubes, bowls)."""
    if height < flat_height:
        return "flat"
    return "tall" if height >= tall_height else "compact"


def family_of(color: str) -> int:
    """Pixel family index a named color is searched in."""
    return FAMILIES.index(COLOR_FAMILY[color])

import numpy as np
import pytest

from perception.naming import FAMILIES, color_families, parse_name, segment_color, shape_class


@pytest.mark.parametrize(
    "name, color, shape, cls",
    [
        ("red cube", "red", "cube", "compact"),
        ("Green Plate", "green", "plate", "flat"),
        ("grey mug", "gray", "mug", "tall"),
        ("the violet blocks", "purple", "block", "compact"),
        ("cube", None, "cube", "compact"),
        ("magenta thing", "pink", None, None),
        ("unicorn", None, None, None),
    ],
)
def test_parse_name(name, color, shape, cls):
    q = parse_name(name)
    assert (q.color, q.shape, q.shape_class) == (color, shape, cls)


# Object colors as the simulator defines them (RGB in [0, 1]) and the name each must get,
# both fully lit and with a side face at 55% brightness.
COLORS = {
    "red": (0.85, 0.12, 0.10), "green": (0.15, 0.70, 0.20), "blue": (0.12, 0.25, 0.85),
    "yellow": (0.95, 0.85, 0.10), "purple": (0.55, 0.20, 0.75), "orange": (0.98, 0.50, 0.05),
    "cyan": (0.10, 0.80, 0.85), "pink": (0.97, 0.55, 0.75), "white": (0.95, 0.95, 0.93),
    "black": (0.08, 0.08, 0.08), "brown": (0.50, 0.32, 0.16),
}


@pytest.mark.parametrize("name", sorted(COLORS))
def test_segment_color_names_lit_and_shaded_faces(name):
    rgb = np.asarray(COLORS[name])
    lit = np.tile((rgb * 255).astype(np.uint8), (60, 1))
    shaded = np.tile((rgb * 0.55 * 255).astype(np.uint8), (40, 1))
    assert segment_color(np.concatenate([lit, shaded])) == name


def test_color_families_shape_and_range():
    img = np.zeros((4, 5, 3), np.uint8)
    img[0] = (220, 30, 25)
    img[1] = (30, 60, 220)
    fam = color_families(img)
    assert fam.shape == (4, 5)
    assert FAMILIES[fam[0, 0]] == "red" and FAMILIES[fam[1, 0]] == "blue"
    assert FAMILIES[fam[3, 0]] == "achromatic"


def test_shape_class_thresholds():
    assert shape_class(0.008, 0.025, 0.07) == "flat"
    assert shape_class(0.04, 0.025, 0.07) == "compact"
    assert shape_class(0.12, 0.025, 0.07) == "tall"

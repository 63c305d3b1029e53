import numpy as np
import pytest

from perception.annotate import (
    _OUTLINE_COLORS,
    annotate,
    annotation_scale,
    image_pixels,
    legend_entries,
    save_png,
)

WHITE = (255, 255, 255)


def test_markers_are_white_discs_with_a_black_rim_at_their_pixels():
    rgb = np.full((60, 80, 3), 90, np.uint8)
    pixels = np.array([[10, 10], [60, 40], [200, 5]])  # the last one is outside the image
    out = annotate(rgb, pixels, scale=1.0)
    assert out.shape == rgb.shape and out.dtype == np.uint8
    radius = 7  # max(7, 1.5% of 80 px)
    for u, v in pixels[:2]:
        # inside the disc, off the digit: white; just inside the radius: the black rim
        assert tuple(out[v - radius + 3, u]) == WHITE and tuple(out[v, u - radius + 2]) == WHITE
        rim = out[v, u + radius - 1: u + radius + 1].astype(int)
        assert rim.max(axis=-1).min() < 100  # dark (anti-aliased black) at the radius
        # outside the disc: the image as it was
        assert tuple(out[v, u + radius + 3]) == (90, 90, 90)
    changed = (out != 90).any(axis=-1)
    ys, xs = np.nonzero(changed)
    # every drawn pixel belongs to one of the two in-image discs
    d = np.minimum(np.hypot(xs - 10, ys - 10), np.hypot(xs - 60, ys - 40))
    assert d.max() <= radius + 2  # the rim, anti-aliased
    np.testing.assert_array_equal(rgb, 90)  # input untouched


def test_digits_differ_between_markers():
    rgb = np.full((60, 120, 3), 90, np.uint8)
    out = annotate(rgb, np.array([[20, 30], [90, 30], [90, 30]]), scale=1.0)
    a = out[18:43, 8:33].astype(int)
    b = annotate(rgb, np.array([[20, 30]]), scale=1.0)[18:43, 8:33].astype(int)
    np.testing.assert_array_equal(a, b)  # marker 0 drawn the same whatever follows
    one = annotate(rgb, np.array([[0, 0], [20, 30]]), scale=1.0)[18:43, 8:33]
    assert (one != out[18:43, 8:33]).any()  # "1" is not "0"
    # a later index is drawn on top: the disc at (90, 30) shows "2", not "1"
    two = annotate(rgb, np.array([[0, 0], [0, 0], [90, 30]]), scale=1.0)
    np.testing.assert_allclose(out[25:36, 85:96], two[25:36, 85:96], atol=2)  # anti-aliasing


def test_upscaled_markers_sit_at_image_pixels():
    rgb = np.full((30, 40, 3), 90, np.uint8)
    s = annotation_scale(40)
    assert s == 16.0 and annotation_scale(640) == 1.0 and annotation_scale(320) == 2.0
    out = annotate(rgb, np.array([[5, 20]]))
    assert out.shape == (480, 640, 3)
    (u, v), = image_pixels(np.array([[5, 20]]), s)
    assert (u, v) == (88, 328)  # the centre of render pixel (5, 20) in the 16x image
    radius = round(0.015 * 640)
    assert tuple(out[v - radius + 3, u]) == WHITE  # the disc is there, off the digit
    assert tuple(out[v, u + radius + 3]) == (90, 90, 90)


def test_mask_outline_follows_the_mask_boundary(tmp_path):
    rgb = np.zeros((30, 40, 3), np.uint8)
    mask = np.zeros((30, 40), bool)
    mask[10:20, 10:20] = True
    out = annotate(rgb, np.zeros((0, 2), int), masks={"box": mask})
    assert out.shape == (480, 640, 3)  # small renders are scaled to ~640 px wide
    drawn = out.any(axis=-1)
    ys, xs = np.nonzero(drawn)
    # the outline: the scaled square's border (160..319 px), nothing inside or far outside
    assert xs.min() >= 158 and xs.max() <= 321 and ys.min() >= 158 and ys.max() <= 321
    assert not drawn[200:280, 200:280].any()
    assert drawn[160, 200:280].all() and drawn[200:280, 160].all()
    r, g, b = (int(c) for c in out[160, 240])  # the first outline color, anti-aliased
    expect = _OUTLINE_COLORS[0]
    assert abs(r - expect[0]) < 40 and abs(g - expect[1]) < 40 and b == expect[2]
    path = save_png(out, tmp_path / "a" / "x.png")
    assert path.exists() and path.stat().st_size > 0
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        annotate(np.zeros((4, 4)), np.zeros((0, 2)))


def test_legend_maps_index_ranges_to_objects_below_an_unchanged_image():
    assert legend_entries(["red cube"] * 3 + ["plate", "red cube"]) == [
        ("0-2", "red cube"), ("3", "plate"), ("4", "red cube")]
    assert legend_entries([]) == []
    rgb = np.full((60, 80, 3), 90, np.uint8)
    pixels = np.array([[10, 10], [60, 40]])
    plain = annotate(rgb, pixels, scale=1.0)
    with_legend = annotate(rgb, pixels, scale=1.0, labels=["red cube", "green plate"])
    assert with_legend.shape[1] == 80 and with_legend.shape[0] > 60
    np.testing.assert_array_equal(with_legend[:60], plain)  # pixel coordinates still hold
    strip = with_legend[60:]
    assert (strip == 255).mean() > 0.7 and (strip < 128).any()  # a white strip with text
    with pytest.raises(ValueError, match="labels has 1 entries for 2 keypoints"):
        annotate(rgb, pixels, labels=["red cube"])

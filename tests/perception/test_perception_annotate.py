import numpy as np
import pytest

from perception.annotate import annotate, save_png


def test_markers_are_drawn_at_their_pixels_and_numbered():
    rgb = np.full((60, 80, 3), 90, np.uint8)
    pixels = np.array([[10, 10], [60, 40], [200, 5]])  # the last one is outside the image
    out = annotate(rgb, pixels, scale=1.0)
    assert out.shape == rgb.shape and out.dtype == np.uint8
    # the disc centre region is white or black (marker + digit), the far corner untouched
    for u, v in pixels[:2]:
        patch = out[v - 3:v + 4, u - 3:u + 4]
        assert (patch != 90).all(axis=-1).mean() > 0.9
    np.testing.assert_array_equal(out[55:, :5], rgb[55:, :5])
    np.testing.assert_array_equal(rgb, 90)  # input untouched


def test_digits_differ_between_markers():
    rgb = np.full((60, 120, 3), 90, np.uint8)
    out = annotate(rgb, np.array([[20, 30], [90, 30], [90, 30]]), scale=1.0)
    a = out[18:43, 8:33].astype(int)
    b = annotate(rgb, np.array([[20, 30]]), scale=1.0)[18:43, 8:33].astype(int)
    np.testing.assert_array_equal(a, b)  # marker 0 drawn the same whatever follows
    one = annotate(rgb, np.array([[0, 0], [20, 30]]), scale=1.0)[18:43, 8:33]
    assert (one != out[18:43, 8:33]).any()  # "1" is not "0"


def test_upscaling_and_mask_outline(tmp_path):
    rgb = np.zeros((30, 40, 3), np.uint8)
    mask = np.zeros((30, 40), bool)
    mask[10:20, 10:20] = True
    out = annotate(rgb, np.zeros((0, 2), int), masks={"box": mask})
    assert out.shape == (480, 640, 3)  # small renders are scaled to ~640 px wide
    assert out.any()  # the outline
    path = save_png(out, tmp_path / "a" / "x.png")
    assert path.exists() and path.stat().st_size > 0
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        annotate(np.zeros((4, 4)), np.zeros((0, 2)))

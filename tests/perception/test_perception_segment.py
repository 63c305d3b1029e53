import numpy as np
import pytest
from conftest import Box, look_at, raycast

from perception.errors import CheckpointError, NoTableError, ObjectNotFoundError
from perception.segment import (
    SEGMENTERS,
    ClassicalSegmenter,
    OracleSegmenter,
    SegmentConfig,
    clean_masks,
    make_segmenter,
)
from perception.view import View


def _view(frame, cam, name="front"):
    return View(name, frame["rgb"], frame["depth"], cam.K, cam.T_world_cam, frame["seg"], 3.0)


def test_registry_lists_the_three_segmenters():
    assert {"oracle", "classical", "sam"} <= set(SEGMENTERS)
    with pytest.raises(ValueError, match="unknown segmenter 'nope'; choose from"):
        SegmentConfig(name="nope")


def test_oracle_masks_equal_the_seg_render(scene):
    frames, cams, g2o, boxes = scene
    view = _view(frames["front"], cams["front"])
    masks = OracleSegmenter(geom_to_object=g2o).segment(view, [b.name for b in boxes])
    for i, b in enumerate(boxes):
        np.testing.assert_array_equal(masks[b.name], frames["front"]["seg"] == i + 1)


def test_oracle_unknown_name_is_a_specific_error(scene):
    frames, cams, g2o, _ = scene
    with pytest.raises(ObjectNotFoundError, match="no object named \\['purple cube'\\]") as err:
        OracleSegmenter(geom_to_object=g2o).segment(_view(frames["front"], cams["front"]), ["purple cube"])
    assert err.value.names == ("purple cube",)
    with pytest.raises(ValueError, match="needs geom_to_object"):
        make_segmenter(SegmentConfig(name="oracle"))


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


def test_classical_finds_named_objects_without_labels(scene):
    frames, cams, _, boxes = scene
    view = _view(frames["front"], cams["front"])
    masks = ClassicalSegmenter().segment(view, [b.name for b in boxes])
    assert set(masks) == {b.name for b in boxes}
    for i, b in enumerate(boxes):
        assert _iou(masks[b.name], frames["front"]["seg"] == i + 1) > 0.8, b.name


def test_classical_uses_shape_to_tell_cube_from_plate():
    cam = look_at((0.75, 0.0, 0.55), (0.0, 0.0, 0.0))
    boxes = [Box("green cube", (0.05, -0.12, 0.02), (0.02, 0.02, 0.02), (40, 180, 50)),
             Box("green plate", (-0.1, 0.08, 0.005), (0.06, 0.06, 0.005), (40, 180, 50))]
    frame, _ = raycast(cam, boxes)
    masks = ClassicalSegmenter().segment(_view(frame, cam), ["green plate", "green cube"])
    for i, b in enumerate(boxes):
        assert _iou(masks[b.name], frame["seg"] == i + 1) > 0.8, b.name


def test_classical_absent_color_is_missing_and_gibberish_is_an_error(scene):
    frames, cams, _, _ = scene
    view = _view(frames["front"], cams["front"])
    assert ClassicalSegmenter().segment(view, ["yellow cube"]) == {}
    with pytest.raises(ObjectNotFoundError, match="cannot ground \\['unicorn'\\]"):
        ClassicalSegmenter().segment(view, ["unicorn"])


def test_classical_camera_without_table_raises_no_table():
    # looking horizontally over an empty table edge: only a wall of one box fills the view
    cam = look_at((0.0, 0.0, 0.3), (1.0, 0.0, 0.3), width=64, height=48)
    wall = [Box("red wall", (0.5, 0.0, 0.3), (0.01, 2.0, 2.0), (220, 30, 25))]
    frame, _ = raycast(cam, wall, table_half=(0.0, 0.0))
    with pytest.raises(NoTableError, match="no horizontal plane|sees no table"):
        ClassicalSegmenter().segment(_view(frame, cam), ["red cube"])


def test_clean_masks_drops_small_and_large():
    valid = np.ones((20, 20), bool)
    big = np.ones((20, 20), bool)
    small = np.zeros((20, 20), bool)
    small[0, :3] = True
    ok = np.zeros((20, 20), bool)
    ok[5:15, 5:15] = True
    kept, dropped = clean_masks({"big": big, "small": small, "ok": ok}, valid, SegmentConfig())
    assert set(kept) == {"ok"} and set(dropped) == {"big", "small"}
    assert kept["ok"].sum() == 64  # 10x10 eroded by one pixel
    assert "max_mask_fraction" in dropped["big"] and "min_mask_pixels" in dropped["small"]


def test_sam_without_checkpoint_says_what_to_do(tmp_path):
    with pytest.raises(CheckpointError, match="segmentation.sam.checkpoint"):
        make_segmenter(SegmentConfig(name="sam"))
    cfg = SegmentConfig(name="sam")
    cfg.sam.checkpoint = str(tmp_path / "missing.pth")
    with pytest.raises(CheckpointError, match="does not exist"):
        make_segmenter(cfg)


"""Episode recordings: round trip, checksum, truncation, atomic write."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from vls.recording import EpisodeRecorder, RecordingError, read_recording, write_recording


def _recorder(rng: np.random.Generator) -> EpisodeRecorder:
    rec = EpisodeRecorder({"task": "touch_cube", "seed": 3, "config": {"steering": {"batch_size": 4}},
                           "objects": {"red cube": "red_cube", "blue cube": "blue_cube", "a": "a"}})
    rec.add_perception(
        0,
        {"rgb": rng.integers(0, 255, (24, 32, 3), dtype=np.uint8),
         "depth": rng.random((24, 32), dtype=np.float32), "seg": rng.integers(-1, 9, (24, 32)).astype(np.int32)},
        {"name": "front", "K": np.eye(3), "T_world_cam": np.eye(4), "width": 32, "height": 24},
        {"xyz": rng.random((5, 3)), "labels": ["red cube"] * 5, "pixels": rng.random((5, 2)),
         "objects": {"red cube": "red_cube"}},
    )
    for _ in range(3):
        rec.add_step({"qpos": rng.random(7, dtype=np.float32), "gripper": np.ones(1, np.float32)},
                     rng.random(8), {"qpos": rng.random(9), "qvel": rng.random(9)})
    rec.add_chunk({"seed": 123, "step": 0, "stage": 1, "lam": 2.5, "chunk": rng.random((8, 8)),
                   "trace": {"reward": rng.random(5), "ess": rng.random(5)}, "note": None})
    rec.add_vlm({"kind": "generate", "prompt": "touch the red cube", "reply": "num_stages = 1\n"})
    rec.add_stage_event({"chunk": 0, "decision": "advance", "stage": 2})
    rec.outcome = {"success": True, "touched": "red cube"}
    return rec


def test_round_trip_keeps_every_value(tmp_path):
    rng = np.random.default_rng(0)
    rec = _recorder(rng)
    path = tmp_path / "ep" / "recording.h5"
    checksum = rec.save(path)
    back = read_recording(path.parent)  # a folder resolves to its recording.h5
    assert back.checksum == checksum and back.format_version == 1
    want = rec.to_dict()
    assert back.meta == want["meta"]
    assert list(back.meta["objects"]) == ["red cube", "blue cube", "a"]  # insertion order kept
    p = back.perception[0]
    np.testing.assert_array_equal(p["frames"]["rgb"], want["perception"][0]["frames"]["rgb"])
    assert p["frames"]["depth"].dtype == np.float32 and p["frames"]["seg"].dtype == np.int32
    assert p["keypoints"]["labels"] == ["red cube"] * 5
    np.testing.assert_array_equal(back["steps"]["action"], want["steps"]["action"])
    assert back["steps"]["obs"]["qpos"].shape == (3, 7)
    c = back.chunks[0]
    assert c["seed"] == 123 and c["note"] is None and c["lam"] == 2.5
    np.testing.assert_array_equal(c["trace"]["ess"], want["chunks"][0]["trace"]["ess"])
    assert back["vlm"][0]["reply"] == "num_stages = 1\n"
    assert back["stage_events"] == want["stage_events"] and back["outcome"] == want["outcome"]
    assert list(tmp_path.joinpath("ep").iterdir()) == [path]  # no temp file left behind


def test_checksum_names_the_corrupt_dataset(tmp_path):
    path = tmp_path / "recording.h5"
    _recorder(np.random.default_rng(1)).save(path)
    with h5py.File(path, "r+") as f:  # flip one value in place, keep the stored digest
        ds = f["chunks/00000/chunk"]
        ds[0, 0] = ds[0, 0] + 1.0
    with pytest.raises(RecordingError, match=r"/chunks/00000/chunk.*checksum"):
        read_recording(path)
    read_recording(path, verify=False)  # still readable when asked not to verify


def test_dropped_or_added_dataset_is_reported(tmp_path):
    path = tmp_path / "recording.h5"
    _recorder(np.random.default_rng(2)).save(path)
    with h5py.File(path, "r+") as f:
        del f["outcome"]
    with pytest.raises(RecordingError, match="missing dataset.*outcome"):
        read_recording(path)


def test_truncated_file_gets_a_clear_error(tmp_path):
    path = tmp_path / "recording.h5"
    _recorder(np.random.default_rng(3)).save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match="truncated|damaged"):
        read_recording(path)


def test_other_files_are_refused(tmp_path):
    with pytest.raises(RecordingError, match="no recording"):
        read_recording(tmp_path / "nothing.h5")
    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(RecordingError, match="not a VLS episode recording"):
        read_recording(plain)


def test_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "recording.h5"
    with pytest.raises(TypeError):
        write_recording(path, {"meta": {"bad": object()}})
    assert list(tmp_path.iterdir()) == []

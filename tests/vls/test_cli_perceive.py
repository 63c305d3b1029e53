"""``vls perceive``: keypoints.json's pixel coordinates are those of the annotated.png beside it."""

import json

import cv2
import numpy as np
import pytest

from vls.cli import main

pytest.importorskip("sim")


def test_keypoint_pixels_land_on_the_markers_of_the_png(tmp_path, capsys):
    out = tmp_path / "p"
    assert main(["perceive", "--task", "touch_cube", "--seed", "1", "--out", str(out)]) == 0
    doc = json.loads((out / "keypoints.json").read_text())
    png = cv2.cvtColor(cv2.imread(str(out / "annotated.png")), cv2.COLOR_BGR2RGB)
    assert png.shape[1] == 640 and png.shape[0] > 480  # 2x the 320x240 render, legend below
    radius = max(7, round(0.015 * 640))
    for u, v in doc["pixels"]:
        assert 0 <= u < 640 and 0 <= v < 480
        above = png[v - radius + 3, u].astype(int)   # inside the disc, above the digit
        assert (above > 235).all(), (u, v, above)
        outside = png[v, min(u + radius + 4, 639)].astype(int)
        assert not (outside > 235).all()             # the table, not a disc
    # the printed table gives the same coordinates
    text = capsys.readouterr().out
    u, v = doc["pixels"][0]
    assert f"{u:4d} {v:4d}" in text.splitlines()[1]
    # below the image: the white legend strip
    assert np.all(png[481:, :5] == 255)


def test_a_libero_scene_is_perceived_and_its_compiled_model_reloads(tmp_path, capsys):
    """Any world of the registry, not only the tabletop: LIBERO's model comes out of robosuite,
    so the scene is written as the compiled model (scene.mjb) and reloads with the same state."""
    import mujoco

    from sim.libero import require_libero

    require_libero()
    out = tmp_path / "l"
    assert main(["perceive", "--task", "libero_spatial/0", "--seed", "10", "--out", str(out)]) == 0
    doc = json.loads((out / "keypoints.json").read_text())
    assert {"black bowl 1", "black bowl 2", "plate"} <= set(doc["centres"])
    model = mujoco.MjModel.from_binary_path(str(out / "scene.mjb"))
    state = json.loads((out / "state.json").read_text())
    assert state["task"] == "libero_spatial/0" and len(state["qpos"]) == model.nq
    data = mujoco.MjData(model)
    data.qpos[:] = state["qpos"]
    mujoco.mj_forward(model, data)
    bowl = np.asarray(doc["centres"]["black bowl 1"])
    body = int(np.argmin(np.linalg.norm(data.xpos - bowl, axis=1)))
    assert np.linalg.norm(data.xpos[body][:2] - bowl[:2]) < 0.02  # a body where perception saw the bowl

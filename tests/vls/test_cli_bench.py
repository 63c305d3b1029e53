"""``vls bench {perception,sim,sandbox,base}`` on tiny sizes (``latency``: test_steering_bench)."""

import json

import pytest

from vls.cli import main
from vls.commands.bench_perception import format_table, run_benchmark, scene_plan

pytest.importorskip("sim")


def test_scene_plan_covers_tasks_and_perturbations_evenly():
    plan = scene_plan(20, ["a", "b"], ["p", "q", "r", "s", "t"], seed=7)
    assert plan[0] == ("a", "p", 7) and plan[1] == ("b", "p", 8) and plan[2] == ("a", "q", 9)
    pairs = {(t, p) for t, p, _ in plan}
    assert len(pairs) == 10 and len({s for *_, s in plan}) == 20


def test_tiny_perception_benchmark_reports_every_metric(tmp_path, capsys):
    res = run_benchmark(2, ["touch_cube"], ["none", "distractor"], ["oracle"], latency_scenes=1,
                        progress=False)
    r = res["segmenters"]["oracle"]
    assert r["within_1cm"] == 1.0 and r["coverage_task"] == 1.0 and r["label_accuracy"] == 1.0
    assert r["keypoints"] >= 3 and r["keypoints_per_object"] >= 1
    assert set(r["latency_ms_median"]) == {"320x240", "640x480"}
    assert "oracle" in format_table(res)
    assert main(["bench", "perception", "--scenes", "1", "--tasks", "touch_cube", "--perturbations",
                 "none", "--segmenters", "oracle", "--latency-scenes", "0", "--no-progress",
                 "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "benchmark.json").read_text())
    assert doc["scenes"] == 1 and "640x480" not in doc["segmenters"]["oracle"]["latency_ms_median"]
    assert "oracle" in capsys.readouterr().out


def test_bench_perception_refuses_an_unknown_task(tmp_path, capsys):
    assert main(["bench", "perception", "--tasks", "fly", "--out", str(tmp_path)]) == 2
    assert "unknown task 'fly'" in capsys.readouterr().err


def test_bench_sim_writes_its_json(tmp_path):
    assert main(["bench", "sim", "--task", "touch_cube", "--steps", "3", "--frames", "1",
                 "--width", "64", "--height", "48", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "sim_bench.json").read_text())
    assert doc["task"] == "touch_cube" and doc["control_steps_per_s"] > 0
    assert doc["physics_steps_per_s"] > doc["control_steps_per_s"]
    assert doc["render_ms"]["raycast_depth_seg"] > 0


def test_bench_sandbox_times_the_builtin_programs(tmp_path):
    assert main(["bench", "sandbox", "--repeats", "2", "--B", "2", "--T", "4", "--K", "3",
                 "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "sandbox_bench.json").read_text())
    assert [r["program"] for r in doc["programs"]] == ["reach_weighted", "pick_two_stages"]
    assert all(r["replay_ms"] > 0 and r["direct_ms"] > 0 for r in doc["programs"])
    assert doc["cold_validation_s"] > 0


def test_bench_names_every_benchmark(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = capsys.readouterr().out
    for name in ("latency", "perception", "sim", "base", "sandbox"):
        assert f"vls bench {name}" in text


@pytest.mark.slow  # one real base-policy episode (~15 s)
def test_bench_base_one_episode(tmp_path):
    assert main(["bench", "base", "--tasks", "touch_cube", "--policies", "flow", "--perturbations",
                 "none", "--episodes", "1", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "base_eval.json").read_text())
    (row,) = doc["rows"]
    assert row["checkpoint"] == "flow_touch_cube" and row["n"] == 1
    assert (tmp_path / "base_eval.md").read_text().startswith("| policy |")

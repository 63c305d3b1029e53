import json

import pytest

from perception.benchmark import format_table, main, run_benchmark, scene_plan

pytest.importorskip("sim")


def test_scene_plan_covers_tasks_and_perturbations_evenly():
    plan = scene_plan(20, ["a", "b"], ["p", "q", "r", "s", "t"], seed=7)
    assert plan[0] == ("a", "p", 7) and plan[1] == ("b", "p", 8) and plan[2] == ("a", "q", 9)
    pairs = {(t, p) for t, p, _ in plan}
    assert len(pairs) == 10 and len({s for *_, s in plan}) == 20


def test_tiny_benchmark_reports_every_metric(tmp_path, capsys):
    res = run_benchmark(2, ["touch_cube"], ["none", "distractor"], ["oracle"], latency_scenes=1,
                        progress=False)
    r = res["segmenters"]["oracle"]
    assert r["within_1cm"] == 1.0 and r["coverage_task"] == 1.0 and r["label_accuracy"] == 1.0
    assert r["keypoints"] >= 3 and r["keypoints_per_object"] >= 1
    assert set(r["latency_ms_median"]) == {"320x240", "640x480"}
    assert "oracle" in format_table(res)
    assert main(["--scenes", "1", "--tasks", "touch_cube", "--perturbations", "none", "--segmenters",
                 "oracle", "--latency-scenes", "0", "--no-progress", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "benchmark.json").read_text())
    assert doc["scenes"] == 1 and "640x480" not in doc["segmenters"]["oracle"]["latency_ms_median"]
    assert "oracle" in capsys.readouterr().out

"""``vls bench latency`` end to end on the toy policy (tiny sizes)."""

import json

from vls.cli import main


def test_bench_latency_writes_latency_json(tmp_path, capsys):
    out = tmp_path / "bench"
    code = main(["bench", "latency", "--toy", "--policy", "flow", "--B", "4", "--T", "2",
                 "--steps", "3", "--repeats", "2", "--warmup", "0", "--out", str(out),
                 "--set", "steering.rbf_kernel=median"])
    assert code == 0
    data = json.loads((out / "latency.json").read_text())
    assert {"device", "B", "T", "steps", "unsteered_ms", "steered_ms", "ratio"} <= set(data)
    assert (data["device"], data["B"], data["T"], data["steps"]) == ("cpu", 4, 2, 3)
    assert abs(data["ratio"] - data["steered_ms"] / data["unsteered_ms"]) < 0.01
    assert "steer/base_prediction" in data["phases_ms"]
    assert (out / "profile.txt").exists() and "rbf_kernel: median" in (out / "config.yaml").read_text()
    assert "ratio" in capsys.readouterr().out
    cfg = (out / "config.yaml").read_text()
    assert "preset: tabletop" in cfg and "lambda_max: 10000.0" in cfg  # the default preset's value


def test_bench_latency_preset_sets_the_steered_side(tmp_path):
    out = tmp_path / "bench"
    assert main(["bench", "latency", "--toy", "--preset", "calvin", "--B", "3", "--T", "2", "--steps", "2",
                 "--repeats", "1", "--warmup", "0", "--no-profile", "--out", str(out)]) == 0
    cfg = (out / "config.yaml").read_text()
    assert "preset: calvin" in cfg and "lambda_max: 100.0" in cfg  # Table 2, CALVIN column
    assert json.loads((out / "latency.json").read_text())["steps"] == 2  # --steps wins over the preset

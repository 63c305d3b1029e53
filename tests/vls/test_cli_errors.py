"""Every user-facing error of the CLI: one line naming the file or key, a fitting exit code
(2 for usage), no traceback."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from vls.cli import explain, main


def _one_line_error(capsys, *needles: str) -> str:
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert "Traceback" not in cap.err + cap.out
    lines = [ln for ln in err.splitlines() if ln.startswith("vls ")]
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("vls ")


@pytest.mark.parametrize("what, expected", [
    ("tasks", {"touch_cube", "place_cube"}),
    ("methods", {"base", "vls", "vls-no-fk", "best-of-n", "itps"}),
    ("perturbations", {"none", "position", "distractor", "swap", "color"}),
    ("presets", {"tabletop", "libero", "calvin", "libero_pro", "real_world"}),
    ("policies", {"diffusion", "flow", "diffusion_touch_cube", "flow_place_cube"}),
    ("backends", {"vlm: mock", "eval: local", "eval: ray"}),
])
def test_list_prints_one_name_per_line(what, expected, capsys):
    assert main(["list", what]) == 0
    names = capsys.readouterr().out.splitlines()
    assert expected <= set(names)
    assert not any(n.startswith((".", "_")) for n in names)


def test_malformed_yaml_names_the_file_and_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("steering:\n  batch_size: [1\n")
    assert main(["run", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    _one_line_error(capsys, str(bad), "not valid YAML", "line")
    assert main(["eval", "--suite", str(bad), "--out", str(tmp_path / "e")]) == 2
    _one_line_error(capsys, str(bad), "not valid YAML")


def test_folders_and_binaries_are_not_config_files(tmp_path, capsys):
    assert main(["run", "--config", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    _one_line_error(capsys, "is a folder, not a file")
    binary = tmp_path / "x.yaml"
    binary.write_bytes(b"\x7fELF\x00\x01\x02")
    assert main(["eval", "--suite", str(binary), "--out", str(tmp_path / "e")]) == 2
    _one_line_error(capsys, "binary file")
    assert main(["run", "--config", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")]) == 2
    _one_line_error(capsys, "does not exist")


@pytest.mark.parametrize("value", ["nan", ".nan", "inf", "-.inf"])
def test_non_finite_floats_are_refused(value, tmp_path, capsys):
    assert main(["run", "--set", f"steering.lambda_max={value}", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "steering.lambda_max", "not a finite number")


@dataclasses.dataclass
class Inner:
    x: float = 1.0
    y: float | None = None


@dataclasses.dataclass
class Outer:
    inner: Inner = dataclasses.field(default_factory=Inner)


def test_finite_check_covers_every_float_field():
    from vls.config import from_dict

    assert from_dict(Outer, {"inner": {"x": "3e-3", "y": None}}).inner.x == 0.003
    for bad in (float("nan"), float("inf"), "nan", "-inf"):
        with pytest.raises(ValueError, match=r"Outer\.inner\.(x|y): .* not a finite number"):
            from_dict(Outer, {"inner": {"x": bad}})
        with pytest.raises(ValueError, match="not a finite number|does not fit"):
            from_dict(Outer, {"inner": {"y": bad}})


def test_cuda_without_cuda_is_a_usage_error(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    assert main(["run", "--device", "cuda", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "--device cuda", "no usable CUDA")
    assert main(["bench", "latency", "--toy", "--device", "cuda", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "no usable CUDA")
    assert main(["eval", "--suite", "suites/quick.yaml", "--set", "device=cuda",
                 "--out", str(tmp_path / "e")]) == 2  # refused before any worker starts
    _one_line_error(capsys, "no usable CUDA")
    assert not (tmp_path / "e" / "episodes").exists()


def test_a_huge_batch_is_refused_before_it_allocates(tmp_path, capsys):
    assert main(["run", "--set", "steering.batch_size=100000000", "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, "steering.batch_size=100000000")


def test_out_of_memory_and_unexpected_errors_are_one_line():
    code, text = explain(MemoryError())
    assert code == 1 and "steering.batch_size" in text
    code, text = explain(RuntimeError("CUDA out of memory. Tried to allocate 20.00 GiB"))
    assert code == 1 and "out of memory" in text
    code, text = explain(RuntimeError("DefaultCPUAllocator: can't allocate memory: you tried"))
    assert code == 1 and "steering.batch_size" in text
    code, text = explain(KeyError("boom"))
    assert code == 1 and text.startswith("KeyError") and "-v" in text and "\n" not in text
    assert explain(ValueError("bad\nsecond line")) == (2, "bad")


def test_an_unknown_policy_lists_only_checkpoints(tmp_path, capsys):
    assert main(["run", "--policy", "nosuch", "--out", str(tmp_path / "o")]) == 2
    line = _one_line_error(capsys, "nosuch", "diffusion_touch_cube")
    assert ".gitignore" not in line and "__init__" not in line


def test_a_used_run_folder_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    (out / "episodes" / "0000").mkdir(parents=True)
    (out / "summary.json").write_text("{}")
    assert main(["run", "--out", str(out)]) == 2
    _one_line_error(capsys, str(out), "--overwrite")
    (out / "notes.txt").write_text("mine")
    assert main(["run", "--out", str(out), "--overwrite"]) == 2
    _one_line_error(capsys, "notes.txt", "did not write")
    assert (out / "notes.txt").exists() and (out / "summary.json").exists()  # nothing deleted


def test_prepare_out_removes_only_what_the_command_wrote(tmp_path):
    from vls.commands.checks import prepare_out

    out = tmp_path / "run"
    owned = ("episodes", "summary.json", "config.yaml")
    prepare_out(out, overwrite=False, owned=owned, command="vls run")  # missing: fine
    out.mkdir()
    (out / "config.yaml").write_text("a: 1")
    prepare_out(out, overwrite=False, owned=owned, command="vls run")  # stopped before an episode
    (out / "episodes" / "0000").mkdir(parents=True)
    with pytest.raises(ValueError, match="already holds results"):
        prepare_out(out, overwrite=False, owned=owned, command="vls run")
    prepare_out(out, overwrite=True, owned=owned, command="vls run")
    assert list(out.iterdir()) == []
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        prepare_out(tmp_path / "file", overwrite=True, owned=owned, command="vls run")


def test_ctrl_c_in_run_reports_the_saved_episodes(tmp_path, capsys, monkeypatch):
    import vls.runner

    out = tmp_path / "run"

    def interrupted_run(cfg, out_dir, **kwargs):
        (Path(out_dir) / "episodes" / "0000").mkdir(parents=True)
        (Path(out_dir) / "episodes" / "0000" / "episode.json").write_text("{}")
        raise KeyboardInterrupt

    monkeypatch.setattr(vls.runner, "run_episodes", interrupted_run)
    assert main(["run", "--episodes", "3", "--out", str(out)]) == 130
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    assert "interrupted: 1/3 episodes saved" in cap.err


def test_replay_what_ifs_are_sampler_and_controller_keys_only(tmp_path, capsys):
    assert main(["replay", str(tmp_path), "--set", "task=place_cube"]) == 2
    _one_line_error(capsys, "'task'", "steering.*")
    assert main(["replay", str(tmp_path), "--set", "perception.cameras=[front]"]) == 2
    _one_line_error(capsys, "'perception.cameras'")
    whatif = tmp_path / "whatif.yaml"
    whatif.write_text("vlm: {backend: openai}\n")
    assert main(["replay", str(tmp_path), "--config", str(whatif)]) == 2
    _one_line_error(capsys, "'vlm'")
    # allowed keys get past the check (and then find no recording here)
    assert main(["replay", str(tmp_path), "--set", "steering.lambda_max=10",
                 "--set", "method=vls-no-fk"]) == 2
    _one_line_error(capsys, "recording.h5")


def test_replay_option_combinations(tmp_path, capsys, monkeypatch):
    assert main(["replay", str(tmp_path), "--no-check"]) == 2
    _one_line_error(capsys, "--no-check", "--rerun")
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "rerun" else real(name, *a))
    assert main(["replay", str(tmp_path), "--rerun"]) == 2
    _one_line_error(capsys, "rerun-sdk", "pip install")


def test_print_config_resolves_the_placeholders(capsys):
    import yaml

    assert main(["run", "--print-config", "--policy", "flow", "--task", "place_cube"]) == 0
    cfg = yaml.safe_load(capsys.readouterr().out)
    assert cfg["task"] == "place_cube" and cfg["policy"] == "flow"
    assert cfg["max_steps"] > 0 and cfg["action_steps"] > 0
    assert cfg["steering"]["mcmc_steps"] is not None
    assert json.dumps(cfg)  # plain values only

"""``vls docs``: the generated pages (configuration reference, results) and ``--write-docs``."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from vls.cli import main

ROOT = Path(__file__).parents[2]


def _rows():
    def row(task, method, pert, k, n=4, policy="diffusion"):
        return {"task": task, "instruction": f"do {task}", "perturbation": pert, "method": method,
                "policy": policy, "n": n, "success_rate": k / n, "ci95": [0.1, 0.9],
                "mean_steps": 30.0, "chunk_ms_median": 200.0, "errors": 1 if method == "vls" else 0}

    return [row("touch_cube", m, p, k) for m, k in (("base", 1), ("vls", 3)) for p in ("none", "position")]


def test_results_page_and_readme_block(tmp_path, capsys):
    ev = tmp_path / "ev"
    ev.mkdir()
    (ev / "results.json").write_text(json.dumps(_rows()))
    (ev / "suite.yaml").write_text(yaml.safe_dump({"name": "product", "overrides": []}))
    (tmp_path / "README.md").write_text("intro\n<!-- RESULTS -->\nstale\n<!-- /RESULTS -->\nend\n")
    out = tmp_path / "docs" / "results.md"
    assert main(["docs", "results", "--from", str(ev), "--out", str(out), "--command", "vls eval X"]) == 0
    page = out.read_text()
    assert "suite `product`" in page and "vls eval X" in page and "commit " in page
    assert "| `base` | 25% (1/4; 10%–90%), 30 steps | 25% (1/4; 10%–90%), 30 steps |" in page
    assert "75% (3/4; 10%–90%), 30 steps [1 crashed]" in page
    assert "Not today's defaults" not in page
    readme = (tmp_path / "README.md").read_text()
    assert "stale" not in readme and readme.startswith("intro\n") and readme.endswith("end\n")
    assert "| touch_cube | diffusion | 25% → 75% | 25% → 75% |" in readme
    assert str(out) in capsys.readouterr().out


def test_results_page_says_when_a_suite_overrides_the_defaults(tmp_path):
    ev = tmp_path / "ev"
    ev.mkdir()
    (ev / "results.json").write_text(json.dumps(_rows()))
    (ev / "suite.yaml").write_text(yaml.safe_dump({"name": "tiny", "overrides": ["steering.num_steps=2"]}))
    assert main(["docs", "results", "--from", str(ev), "--out", str(tmp_path / "r.md"), "--no-readme"]) == 0
    assert "Not today's defaults**: the suite overrides `steering.num_steps=2`" in (tmp_path / "r.md").read_text()


def test_results_from_a_folder_without_results_is_one_line(tmp_path, capsys):
    assert main(["docs", "results", "--from", str(tmp_path), "--out", str(tmp_path / "r.md")]) == 2
    assert "results.json does not exist" in capsys.readouterr().err
    (tmp_path / "results.json").write_text("{not json")
    assert main(["docs", "results", "--from", str(tmp_path), "--out", str(tmp_path / "r.md")]) == 2
    assert "not valid JSON" in capsys.readouterr().err


def _documented_keys(text: str) -> set[str]:
    return set(re.findall(r"^\| (?:`|\*\*)([\w.]+)(?:`|\*\*) \|", text, flags=re.M))


def test_config_reference_lists_every_run_key_with_a_default(tmp_path):
    from vls.config import describe
    from vls.run_config import RunConfig

    out = tmp_path / "configuration.md"
    assert main(["docs", "config", "--out", str(out)]) == 0
    text = out.read_text()
    keys = {r["key"] for r in describe(RunConfig)}
    assert keys <= _documented_keys(text)
    assert "| `steering.lambda_max` | float | `" in text
    assert "| `task` | str | `\"touch_cube\"` |" in text
    # the resolved defaults: the tabletop preset's lambda_max, not the dataclass's generic one
    preset = yaml.safe_load((ROOT / "configs" / "steering" / "tabletop.yaml").read_text())
    lam = (preset.get("steering") or preset).get("lambda_max")
    if lam is not None:
        assert f"| `steering.lambda_max` | float | `{float(lam)}` |" in text


def test_committed_configuration_reference_is_current():
    """docs/configuration.md is generated: after adding or renaming an option, run
    `vls docs config` and commit the page."""
    from vls.commands.docs import config_reference

    committed = _documented_keys((ROOT / "docs" / "configuration.md").read_text())
    current = _documented_keys(config_reference())
    assert committed == current, (
        f"docs/configuration.md is stale (missing {sorted(current - committed)[:5]}, "
        f"gone {sorted(committed - current)[:5]}): run `vls docs config`")


def test_field_docs_reads_dataclass_docstrings():
    from vls.config import field_docs
    from vls.run_config import RunConfig

    docs = field_docs(RunConfig)
    assert docs["task"] and docs["perturbation"]  # "task / perturbation: ..." documents both
    assert "horizon" in docs["max_steps"]


@pytest.mark.slow  # two real episodes (~40 s)
def test_eval_write_docs_on_a_tiny_suite(tmp_path):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(yaml.safe_dump({
        "name": "tiny", "tasks": [{"task": "touch_cube", "instructions": ["touch the red cube"]}],
        "perturbations": ["none"], "methods": ["base", "vls"], "policies": ["diffusion"],
        "episodes": 1, "seed": 1000,
        "overrides": ["steering.num_steps=2", "steering.batch_size=4", "max_steps=16",
                      "video.enabled=false"]}))
    (tmp_path / "README.md").write_text("<!-- RESULTS -->\n<!-- /RESULTS -->\n")
    out = tmp_path / "docs" / "results.md"
    assert main(["eval", "--suite", str(suite), "--workers", "0", "--out", str(tmp_path / "ev"),
                 "--write-docs", str(out)]) == 0
    page = out.read_text()
    assert "suite `tiny`" in page and "--write-docs" in page and "| `vls` |" in page
    assert "Not today's defaults" in page
    assert "| touch_cube | diffusion |" in (tmp_path / "README.md").read_text()

"""Sweep results: per-cell rows with Wilson intervals, results.json / results.md / bar chart."""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

from vls.evaluation.jobs import CELL_FIELDS, EpisodeJob
from vls.evaluation.stats import wilson_interval


def _cells(jobs: list[EpisodeJob]) -> dict[tuple, list[EpisodeJob]]:
    cells: dict[tuple, list[EpisodeJob]] = {}
    for job in jobs:
        cells.setdefault(job.cell, []).append(job)
    return cells


def aggregate(jobs: list[EpisodeJob], results: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell in grid order, over the episodes that have a result.

    ``results`` maps ``job.key`` to the episode record. Crashed episodes count as failures in
    ``n`` and ``success_rate`` (and in ``errors``); ``mean_steps`` and ``chunk_ms_median`` are
    over the episodes that ran. ``unsteered`` counts the episodes whose method wanted reward
    programs and ran unsteered (their reward generation failed); ``wait_share`` is the mean
    share of control steps the robot would have waited for chunks (``vls.runner``).
    """
    rows = []
    for cell, cell_jobs in _cells(jobs).items():
        recs = [results[j.key] for j in cell_jobs if j.key in results]
        ran = [r for r in recs if not r.get("error")]
        k = sum(bool(r["success"]) for r in recs)
        n = len(recs)
        lo, hi = wilson_interval(k, n)
        ms = [r["chunk_ms_median"] for r in ran if r.get("chunk_ms_median") is not None]
        rows.append({
            **dict(zip(CELL_FIELDS, cell, strict=True)),
            "n": n,
            "success_rate": k / n if n else 0.0,
            "ci95": [lo, hi],
            "mean_steps": statistics.fmean(r["steps"] for r in ran) if ran else None,
            "chunk_ms_median": statistics.median(ms) if ms else None,
            "errors": n - len(ran),
            "unsteered": sum(1 for r in ran if r.get("unsteered")),
            "wait_share": (statistics.fmean(r["wait_share"] for r in ran if "wait_share" in r)
                           if any("wait_share" in r for r in ran) else None),
        })
    return rows


def _pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def _num(x: float | None, fmt: str = "{:.1f}") -> str:
    return "–" if x is None else fmt.format(x)


def format_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of all rows (also readable in a terminal)."""
    head = ["task", "instruction", "perturbation", "method", "policy", "n", "success", "95% CI",
            "mean steps", "chunk ms", "errors", "unsteered"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lo, hi = r["ci95"]
        cells = [r["task"], r["instruction"], r["perturbation"], r["method"], r["policy"], str(r["n"]),
                 _pct(r["success_rate"]), f"{_pct(lo)}–{_pct(hi)}", _num(r["mean_steps"]),
                 _num(r["chunk_ms_median"], "{:.0f}"), str(r["errors"]), str(r.get("unsteered", 0))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def pivot_groups(rows: list[dict[str, Any]]):
    """Rows grouped per task/instruction/policy: yields ``(task, instruction, policy, rows,
    perturbations, methods, by)`` with ``by[(method, perturbation)]`` the cell's row."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["instruction"], r["policy"]), []).append(r)
    for (task, instruction, policy), grp in groups.items():
        perts = list(dict.fromkeys(r["perturbation"] for r in grp))
        methods = list(dict.fromkeys(r["method"] for r in grp))
        yield task, instruction, policy, grp, perts, methods, {(r["method"], r["perturbation"]): r for r in grp}


def format_pivot(rows: list[dict[str, Any]]) -> str:
    """Success rate by method (rows) × perturbation (columns), one table per task/instruction/policy."""
    blocks = []
    for task, instruction, policy, _, perts, methods, by in pivot_groups(rows):
        lines = [f"**{task}** — “{instruction}” — {policy} policy", "",
                 "| method | " + " | ".join(perts) + " |", "|---|" + "---|" * len(perts)]
        for m in methods:
            vals = []
            for p in perts:
                r = by.get((m, p))
                vals.append("–" if r is None else f"{_pct(r['success_rate'])} (n={r['n']})")
            lines.append(f"| {m} | " + " | ".join(vals) + " |")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def plot_results(rows: list[dict[str, Any]], path: str | Path) -> None:
    """Grouped bar chart: one panel per task/instruction/policy, perturbations on x, a bar per method,
    Wilson 95% intervals as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["instruction"], r["policy"]), []).append(r)
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 3.2 * len(groups)), squeeze=False)
    for ax, ((task, instruction, policy), grp) in zip(axes[:, 0], groups.items(), strict=True):
        perts = list(dict.fromkeys(r["perturbation"] for r in grp))
        methods = list(dict.fromkeys(r["method"] for r in grp))
        width = 0.8 / len(methods)
        for i, m in enumerate(methods):
            xs, ys, lo, hi = [], [], [], []
            for j, p in enumerate(perts):
                r = next((r for r in grp if r["method"] == m and r["perturbation"] == p), None)
                if r is None:
                    continue
                xs.append(j - 0.4 + width * (i + 0.5))
                ys.append(r["success_rate"])
                lo.append(max(0.0, r["success_rate"] - r["ci95"][0]))
                hi.append(max(0.0, r["ci95"][1] - r["success_rate"]))
            ax.bar(xs, ys, width, yerr=[lo, hi], capsize=3, label=m)
        ax.set_xticks(range(len(perts)), perts)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success rate")
        ax.set_title(f"{task}: “{instruction}” ({policy})", fontsize=10)
        ax.legend(fontsize=8, ncol=min(len(methods), 4), loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_results(rows: list[dict[str, Any]], out_dir: str | Path, *, title: str = "VLS evaluation",
                  notes: list[str] | None = None) -> dict[str, Path]:
    """Write results.json, results.md and results.png under ``out_dir``; returns their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "results.json", "md": out / "results.md", "png": out / "results.png"}
    paths["json"].write_text(json.dumps(rows, indent=2))
    md = [f"# {title}", ""]
    md += [f"- {n}" for n in notes or []]
    md += ["", "Success rate with Wilson 95% intervals; crashed episodes count as failures.", "",
           format_table(rows), "", "## By method and perturbation", "", format_pivot(rows), "",
           f"![success rates]({paths['png'].name})", ""]
    paths["md"].write_text("\n".join(md))
    if rows:
        plot_results(rows, paths["png"])
    return paths


def write_cell_summaries(jobs: list[EpisodeJob], results: dict[str, dict[str, Any]],
                         out_dir: str | Path) -> None:
    """``cells/<cell_id>/summary.json`` per cell, in the schema of ``vls run``'s summary.json."""
    for cell, cell_jobs in _cells(jobs).items():
        recs = [results[j.key] for j in cell_jobs if j.key in results]
        first = cell_jobs[0]
        summary = {
            "success_rate": sum(bool(r["success"]) for r in recs) / len(recs) if recs else 0.0,
            "n_episodes": len(recs),
            "method": first.method,
            "episodes": recs,
            "config": {**dict(zip(CELL_FIELDS, cell, strict=True)), "overrides": list(first.overrides),
                       "seeds": [j.seed for j in cell_jobs]},
        }
        path = Path(out_dir) / "cells" / first.cell_id / "summary.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(summary, indent=2, default=str))

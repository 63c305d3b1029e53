"""``vls eval``: a suite of tasks × perturbations × methods × policies as independent episode jobs."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "evaluate a suite of tasks x perturbations x methods (local pool or Ray)"
DESCRIPTION = """\
Run every cell of a suite file (tasks with their instructions × perturbations × methods ×
policies, `episodes` per cell) as independent episode jobs and write results.json (one row per
cell: success rate with a Wilson 95% interval, mean steps, median chunk latency), results.md,
results.png (bar chart) and cells/<cell>/summary.json. Episode i of every cell uses seed
`seed + i` from the suite, so all methods meet the same scenes and either backend gives the
same results. Finished episodes are stored one JSON each under DIR/episodes/: run the same
command again after an interruption and only the missing episodes run. A stored episode made
under another resolved run config (an edited preset file, other overrides) or other policy
weights runs again; a change of code (e.g. the mock VLM's programs) is not detected: use a new
--out for it. A crashed episode is recorded with its error (a failure) and the sweep goes on.
--set applies to every episode's run config (e.g. --set steering.num_steps=5); --seed is
ignored in favour of the suite's `seed`.

examples:
  vls eval --suite configs/suites/quick.yaml --out outputs/eval_quick
  vls eval --suite configs/suites/product.yaml --workers 2 --out outputs/product --write-docs docs/results.md
  vls eval --suite experiments/001-touch-cube/touch_main.yaml --backend ray --workers 2 --out outputs/touch_main
  vls eval --suite my.yaml --backend ray --address ray://head:10001 --out outputs/big
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--suite", required=True, metavar="FILE",
                        help="suite YAML (a path, or a bundled name such as suites/quick.yaml)")
    parser.add_argument("--backend", choices=["local", "ray"], default="local",
                        help="local process pool (default) or Ray")
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="address of a running Ray cluster (default: start a local one)")
    parser.add_argument("--workers", type=int, default=None,
                        help="parallel episodes (default: CPU cores; 0 = in this process, local only)")
    parser.add_argument("--retry-errors", action="store_true",
                        help="when resuming, run the episodes that crashed last time again")
    parser.add_argument("--episodes", type=int, default=None,
                        help="override the suite's episodes per cell")
    parser.add_argument("--write-docs", metavar="FILE", default=None,
                        help="also render the results into FILE (docs/results.md) and the README's "
                             "results block (vls docs results)")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved suite (with --set and --episodes applied) and exit")
    add_common(parser, out="outputs/eval")


def _suite_path(text: str) -> Path:
    path = Path(text)
    if path.exists():
        from vls.commands.checks import input_file

        return input_file(path, "suite file")
    from vls.resources import config_path

    try:
        return config_path(text)
    except FileNotFoundError:
        raise FileNotFoundError(f"suite file {text} does not exist (nor as a bundled configs/{text})") from None


def _preflight(suite) -> None:
    """Fail before any worker starts when a cell's run config or checkpoint is unusable (every
    episode of it would crash the same way)."""
    from vls.commands.checks import check_batch_size, check_device
    from vls.evaluation import make_jobs
    from vls.evaluation.run_job import job_config
    from vls.policies import load_policy

    seen: dict[tuple, str] = {}
    for job in make_jobs(suite):
        if job.cell in seen:
            continue
        cfg = job_config(job)  # raises ValueError on a bad name or override
        check_device(cfg.device)
        check_batch_size(cfg.steering.batch_size)
        seen[job.cell] = cfg.checkpoint
    for checkpoint in sorted(set(seen.values())):
        load_policy(checkpoint, "cpu")  # FileNotFoundError / CheckpointError (a ValueError)


def interrupted(args: argparse.Namespace) -> str:
    """The line `vls` prints on Ctrl-C: stored episodes against the suite's total."""
    out = Path(args.out)
    done = len(list(out.glob("episodes/*/*.json")))
    total = getattr(args, "_total", None) or "?"
    return f"interrupted: {done}/{total} episodes saved in {out / 'episodes'}; rerun the same command to resume"


def run(args: argparse.Namespace) -> int:
    from vls.evaluation import load_suite, make_backend, run_suite
    from vls.evaluation.report import format_table

    suite = load_suite(_suite_path(args.suite), args.overrides)
    if args.episodes is not None:
        if args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        suite.episodes = args.episodes
    if args.print_config:
        import yaml

        from vls.config import to_dict

        print(yaml.safe_dump(to_dict(suite), sort_keys=False), end="")
        return 0
    backend = make_backend(args.backend, args.workers, args.address)
    if args.backend == "ray":
        from vls.evaluation.backends import require_ray

        try:
            require_ray()
        except RuntimeError as exc:
            print(f"vls eval: error: {exc}", file=sys.stderr)
            return 2
    args._total = suite.num_episodes
    logger.info("suite %s: %d cells × %d episodes = %d episodes on %s (%s workers)",
                args.suite, suite.num_cells, suite.episodes, suite.num_episodes, args.backend,
                getattr(backend, "workers", "?"))
    _preflight(suite)
    out = run_suite(suite, args.out, backend, retry_errors=args.retry_errors)
    print(format_table(out["rows"]))
    ran, wall = out["ran"], out["wall_s"]
    rate = f", {60 * ran / wall:.1f} episodes/min" if ran and wall > 0 else ""
    print(f"\n{ran} episode(s) run in {wall:.0f} s{rate}; {out['reused']} reused from an earlier run")
    code = 0
    errors = sum(r["errors"] for r in out["rows"])
    if errors:
        print(f"{errors} episode(s) crashed; their errors are in {args.out}/episodes/*/*.json")
        if errors == sum(r["n"] for r in out["rows"]):
            code = 1
    steered_rows = [r for r in out["rows"] if r["method"] != "base"]
    unsteered = sum(int(r.get("unsteered") or 0) for r in steered_rows)
    if unsteered:
        total = sum(r["n"] for r in steered_rows)
        print(f"{unsteered}/{total} episodes of steering methods ran UNSTEERED (reward generation "
              "failed)", file=sys.stderr)
        if unsteered == total:
            code = 1
    print(f"results: {Path(args.out) / 'results.md'} (also results.json, results.png, cells/)")
    if args.write_docs:
        import shlex

        from vls.commands.docs import write_results_docs

        argv = getattr(args, "_argv", None) or ["eval", "--suite", args.suite, "--out", args.out]
        command = "vls " + " ".join(shlex.quote(a) for a in argv)
        written = write_results_docs(args.out, args.write_docs, command=command)
        print("docs: " + ", ".join(str(p) for p in written))
    return code

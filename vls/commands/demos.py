"""``vls demos``: record scripted-expert play data (robomimic-style HDF5 + summary)."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "record scripted-expert play data (demos.hdf5, summary.json)"
DESCRIPTION = """\
Run the scripted expert (phase state machine + cvxpy differential-IK QP) for N seeded episodes
of a task and write DIR/demos.hdf5 (robomimic-style: data/demo_<k>/{obs/<key>, actions, states,
dones} with the env config in attributes), DIR/summary.json (success rate, per-demo seed, target,
success and steps) and DIR/config.yaml. Demo i uses env seed S+i. By default the expert's
target cube (and plate) is drawn uniformly per demo, so the data is multimodal play data;
--targets "red cube" fixes it. Only successful demos are written to the HDF5 file. Expert
options can be changed with --set, e.g. --set expert.fast_speed=0.15; --set action_noise=0.01
perturbs the executed joint targets in free-space phases by 0.01 rad (DART), so the data also
shows the expert recovering from small errors; --set expert.grasp_yaw=nearest grasps every cube
with the smallest face-aligned wrist turn (one wrist mode). The bundled place_cube policies use
both.

example:
  nice vls demos --task touch_cube --episodes 500 --seed 0 --out data/touch_cube
  nice vls demos --task place_cube --episodes 400 --seed 20000 --set action_noise=0.01 --set expert.grasp_yaw=nearest --out data/place_cube
  vls demos --task place_cube --perturbation swap --episodes 20 --seed 5 --out outputs/demos

LIBERO: --task names a task (libero_spatial/3) or a whole suite (libero_spatial: its 10 tasks);
demo i of each task starts from the benchmark's official init state S+i (mod 50), the scripted
bowl-on-plate expert acts with OSC deltas, and --targets is "goal" (the BDDL goal's bowl, the
default) or "random" (any bowl of the scene). summary.json has per-task success:
  vls demos --task libero_spatial --episodes 10 --seed 0 --out data/libero_spatial
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", default=None, help="task name, e.g. touch_cube or place_cube")
    parser.add_argument("--episodes", type=int, default=None, help="number of demos (default 10)")
    parser.add_argument("--perturbation", default=None,
                        help="none (default), position, distractor, swap or color")
    parser.add_argument("--targets", default=None,
                        help='"random" (default, play data) or one target name, e.g. "red cube"; '
                             'LIBERO: "goal" (default) or "random"')
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved options and exit")
    add_common(parser, out="outputs/demos")


def libero_tasks(task: str | None) -> list[str] | None:
    """The LIBERO tasks ``--task`` names (a task, or every task of a suite); None for others."""
    from sim.libero import SUITES, tasks

    suite = (task or "").split("/")[0]
    if suite not in SUITES:
        return None
    in_suite = [t for t in tasks() if t.startswith(suite + "/")]
    if "/" not in task:
        return in_suite
    if task not in in_suite:
        raise ValueError(f"unknown task {task!r}; {suite} has {in_suite}")
    return [task]


def resolve_config(args: argparse.Namespace):
    """DemoConfig (LiberoDemoConfig for a LIBERO task or suite) defaults <- --config <- --set
    <- explicit flags (--task, --episodes ...)."""
    from vls.config import build_config

    overrides = list(args.overrides)
    libero = libero_tasks(args.task)
    if libero is not None:
        from sim.libero.demos import LiberoDemoConfig

        for key in ("episodes", "perturbation", "targets"):
            value = getattr(args, key)
            if value is not None:
                overrides.append(f"{key}={value}")
        overrides += [f"seed={args.seed}", f"tasks={libero}"]
        return build_config(LiberoDemoConfig, args.config, overrides)
    from sim.demos import DemoConfig


    for key in ("task", "episodes", "perturbation", "targets"):
        value = getattr(args, key)
        if value is not None:
            overrides.append(f"{key}={value}")
    overrides.append(f"seed={args.seed}")
    return build_config(DemoConfig, args.config, overrides)


def _table(summary: dict, out: Path, elapsed: float) -> str:
    rows = [
        ("task", summary["task"]), ("perturbation", summary["perturbation"]),
        ("seeds", f"{summary['seed']}..{summary['seed'] + summary['n_demos'] - 1}"),
        ("success rate", f"{summary['success_rate']:.1%} ({summary['n_success']}/{summary['n_demos']})"),
        ("steps/demo", f"{summary['steps_mean']:.1f} mean, {summary['steps_max']} max "
                       "(successful demos)"),
        ("wall time", f"{elapsed:.1f} s ({elapsed / max(summary['n_demos'], 1):.2f} s/demo)"),
        ("written", f"{out / 'demos.hdf5'} ({summary['n_success']} demos), {out / 'summary.json'}"),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"{k:<{width}}  {v}" for k, v in rows]
    lines.append("")
    name_w = max([len("targets")] + [len(k) for k in summary["per_target"]])
    lines.append(f"{'targets':<{name_w}}  {'demos':>5}  {'success':>7}")
    for key, row in summary["per_target"].items():
        lines.append(f"{key:<{name_w}}  {row['n']:>5}  {row['success']:>7}")
    return "\n".join(lines)


def _libero_table(summary: dict, out: Path) -> str:
    rows = [f"{'task':<22}  {'success':>7}  failed init states"]
    for task, row in summary["per_task"].items():
        failed = ", ".join(str(f["init_state"]) for f in row["failures"]) or "-"
        rows.append(f"{task:<22}  {row['success']:>3}/{row['n']:<3}  {failed}")
    rows.append(f"{'all':<22}  {summary['n_success']:>3}/{summary['n_demos']:<3}  "
                f"{summary['elapsed_s']:.0f} s; written {out / 'demos.hdf5'}, {out / 'summary.json'}")
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from sim.demos import iter_demos, summarize, write_demos, write_summary
    from vls.config import save_config

    cfg = resolve_config(args)
    if args.print_config:
        import yaml

        from vls.config import to_dict

        print(yaml.safe_dump(to_dict(cfg), sort_keys=False), end="")
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    save_config(cfg, out / "config.yaml")
    from sim.libero.demos import LiberoDemoConfig

    if isinstance(cfg, LiberoDemoConfig):  # one benchmark env per task, written after each
        from sim.libero.demos import run as run_libero

        print(_libero_table(run_libero(cfg, out), out))
        return 0
    demos = []
    t0 = time.perf_counter()
    bar = tqdm(total=cfg.episodes, desc=f"demos {cfg.task}/{cfg.perturbation}", unit="demo",
               dynamic_ncols=True, mininterval=0.5 if sys.stderr.isatty() else 30.0)
    try:
        for demo in iter_demos(cfg):
            demos.append(demo)
            bar.update(1)
            ok = sum(d.success for d in demos)
            bar.set_postfix(success=f"{ok}/{len(demos)}", steps=demo.steps, refresh=False)
    finally:
        bar.close()
    elapsed = time.perf_counter() - t0
    summary = summarize(demos, cfg, elapsed_s=elapsed)
    write_demos(out / "demos.hdf5", demos, cfg)
    write_summary(out / "summary.json", summary)
    print(_table(summary, out, elapsed))
    return 0

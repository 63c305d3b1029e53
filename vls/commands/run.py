"""``vls run``: closed-loop episodes of one task, instruction and method."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "run closed-loop episodes (perception -> VLM rewards -> steered sampling -> controller)"
DESCRIPTION = """\
Run episodes of a task in the simulated world: perceive keypoints on the first frame, have the
VLM write stage-wise reward programs (checked in the sandbox), then per action chunk sample
from the frozen base policy steered by the current stage's reward, execute the first actions
and let the controller adapt λ and switch stages. Episode i uses seed SEED + i. The defaults
need nothing from outside: the mock VLM and the bundled checkpoint <policy>_<task>.

Writes under --out DIR: summary.json, config.yaml (the resolved options) and, per episode,
episodes/NNNN/ with recording.h5 (for `vls replay`), video.mp4 (front camera with keypoints,
the chosen EE trajectory and the stage), keypoints.png (what the VLM saw), transcript.json
(prompts, replies, programs, verdicts) and episode.json.

Options come from the defaults <- --config FILE <- the flags below <- --set key=value, e.g.
--set steering.batch_size=10 --set steering.num_steps=5 --set preset=calvin (the paper's
Table 2 column) --set vlm.backend=openai --set vlm.model=qwen2.5vl:7b.
The VLM's options: vlm.backend, vlm.model, vlm.base_url, vlm.api_key_env (the variable holding
the key), vlm.timeout_s (per request), vlm.time_budget_s (per episode), vlm.wait_notice_s,
vlm.max_retries, vlm.max_repairs, vlm.answer (code | spec), vlm.send_images, vlm.cache_dir.
Every option with its type and default: docs/configuration.md (`vls docs config` writes it);
--print-config shows the values a run would use.

example:
  vls run --task touch_cube --instruction "touch the red cube" --method vls --episodes 2 \\
      --seed 0 --out outputs/demo
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", help="task name (default touch_cube)")
    parser.add_argument("--instruction", help="instruction for the VLM (default: the task's own)")
    parser.add_argument("--method", help="base, vls, an ablation (vls-no-fk ...) or a baseline "
                        "(best-of-n, itps); default vls")
    parser.add_argument("--episodes", type=int, help="number of episodes (default 1)")
    parser.add_argument("--policy", help="diffusion | flow | bundled checkpoint name | checkpoint folder")
    parser.add_argument("--perturbation", help="none (default), position, distractor, swap, color")
    parser.add_argument("--vlm", help="VLM backend: mock (default), openai, replay")
    parser.add_argument("--device", help="torch device (default cpu)")
    parser.add_argument("--max-steps", type=int, help="control steps per episode (default: the task's)")
    parser.add_argument("--no-video", action="store_true", help="skip the MP4s (faster)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results already in --out (default: refuse a used folder)")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved options (step counts resolved) and exit")
    add_common(parser, out="outputs/run")

# what `vls run` writes under --out: a folder holding only these may be overwritten
OWNED = ("episodes", "summary.json", "config.yaml")


def resolve_config(args: argparse.Namespace):
    from vls.run_config import build_run_config

    flags = []
    for name, key in (("task", "task"), ("instruction", "instruction"), ("method", "method"),
                      ("episodes", "episodes"), ("policy", "policy"), ("perturbation", "perturbation"),
                      ("vlm", "vlm.backend"), ("device", "device"), ("max_steps", "max_steps")):
        value = getattr(args, name)
        if value is not None:
            flags.append((key, value))
    flags.append(("seed", args.seed))
    if args.no_video:
        flags.append(("video.enabled", False))
    # flags go in as overrides, quoted so YAML keeps text as text
    overrides = [f"{k}={_yaml_scalar(v)}" for k, v in flags] + list(args.overrides)
    return build_run_config(args.config, overrides)


def _yaml_scalar(value) -> str:
    return json.dumps(value) if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else str(value)


def resolved_dict(cfg) -> dict:
    """The run config as a dict with its 0/None placeholders resolved: ``max_steps`` (the task's
    horizon), ``action_steps`` (the policy's), ``steering.mcmc_steps`` (by policy kind)."""
    from vls.config import to_dict

    data = to_dict(cfg)
    try:
        from vls.policies.checkpoint import resolve_checkpoint

        folder = resolve_checkpoint(cfg.checkpoint)
        pcfg = json.loads((folder / "config.json").read_text())
        pcfg = pcfg.get("policy", pcfg)
        kind = pcfg.get("kind", cfg.policy)
        if not data["action_steps"] and "n_action_steps" in pcfg:
            data["action_steps"] = pcfg["n_action_steps"]
        data["checkpoint"] = str(folder)
        data["policy_kind"] = kind
    except Exception as exc:  # noqa: BLE001 (a missing checkpoint is reported when the run starts)
        logger.debug("could not read the policy's config: %s", exc)
    if data["steering"].get("mcmc_steps") is None and "policy_kind" in data:
        data["steering"]["mcmc_steps"] = 4 if data["policy_kind"] == "diffusion" else 1  # the paper's M
    if not data["max_steps"]:
        try:
            from sim import make_env

            env = make_env(cfg.task, cfg.perturbation, cfg.seed)
            data["max_steps"] = int(env.task.horizon)
            env.close()
        except Exception as exc:  # noqa: BLE001
            logger.debug("could not read the task's horizon: %s", exc)
    return data


def interrupted(args: argparse.Namespace) -> str:
    """The line `vls` prints on Ctrl-C: how many episodes reached the output folder."""
    out = Path(args.out)
    done = len(list(out.glob("episodes/*/episode.json")))
    total = getattr(args, "_total", None) or args.episodes or "?"
    return (f"interrupted: {done}/{total} episodes saved in {out / 'episodes'} (no summary.json); "
            f"rerun with --overwrite to start again")


def run(args: argparse.Namespace) -> int:
    from vls.commands.checks import check_batch_size, check_device, prepare_out
    from vls.runner import format_summary, run_episodes

    if args.config:
        from vls.commands.checks import input_file

        input_file(args.config, "config file")
    cfg = resolve_config(args)
    args._total = cfg.episodes
    if args.print_config:
        import yaml

        print(yaml.safe_dump(resolved_dict(cfg), sort_keys=False), end="")
        return 0
    check_device(cfg.device)
    check_batch_size(cfg.steering.batch_size)
    out = Path(args.out)
    prepare_out(out, overwrite=args.overwrite, owned=OWNED, command="vls run")
    logger.info("%d episode(s) of %s / %r with %s (%s policy, %s VLM), seeds %d..%d", cfg.episodes, cfg.task,
                cfg.instruction or "default instruction", cfg.method, cfg.policy, cfg.vlm.backend,
                cfg.seed, cfg.seed + cfg.episodes - 1)
    summary = run_episodes(cfg, out)
    print(format_summary(summary))
    print(f"\noutputs: {out / 'summary.json'}, {out / 'config.yaml'}")
    first = out / "episodes" / "0000"
    if first.exists():
        print(f"per episode: {first}/ ({', '.join(sorted(p.name for p in first.iterdir()))})")
    if (first / "recording.h5").exists():
        print(f"replay one offline: vls replay {first}")
    errors = sum(1 for r in summary["episodes"] if r.get("error"))
    unsteered = int(summary.get("unsteered") or 0)  # steering method, reward generation failed
    n = summary["n_episodes"]
    if unsteered:
        print(f"\n{unsteered}/{n} episodes ran UNSTEERED (reward generation failed); "
              "their transcript.json says why", file=sys.stderr)
    return 1 if n and (errors == n or unsteered == n) else 0

"""``vls replay``: re-run a recorded episode offline (no simulator) and check it reproduces."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "re-run recorded episodes offline and check every chunk reproduces (or what-if with --set)"
DESCRIPTION = """\
Read an episode's recording.h5 and re-run perception on its camera frames, reward generation
with the VLM answering from the recorded transcript, the controller and the steered sampler on
the recorded observations with the recorded per-chunk seeds; no simulator is involved. Writes
replay.json: {"identical", "max_abs_action_diff", "chunks", ...} with a per-chunk breakdown
(exact on CPU with the recorded thread count). With --set (another λ, batch size, method or
ablation; or a --config YAML of such changes) it is a what-if replay on the same recorded moments: replay.json then reports how the
chosen chunks and their rewards (under the recorded stage's program) change. A run folder
(holding episodes/NNNN/) replays every episode and adds a replay_summary.json. --rerun exports
the episode to a Rerun .rrd file (pip install 'vls[rerun]'). A corrupt or truncated
recording is refused with an error naming what is wrong. Seeds always come from the recording.

examples:
  vls replay outputs/demo/episodes/0000
  vls replay outputs/demo                                # every episode of a run
  vls replay outputs/demo/episodes/0000 --set steering.lambda_max=10 --out outputs/whatif
  vls replay outputs/demo/episodes/0000 --rerun          # episode.rrd beside the recording
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("episode_dir", metavar="EPISODE_DIR",
                        help="episode folder with recording.h5 (or a run folder with episodes/)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="where replay.json goes (default: the episode folder)")
    parser.add_argument("--device", default=None, help="torch device (default: the recorded one)")
    parser.add_argument("--rerun", nargs="?", const="", default=None, metavar="FILE",
                        help="also export a Rerun .rrd (default EPISODE_DIR/episode.rrd)")
    parser.add_argument("--no-check", action="store_true",
                        help="with --rerun: only export, do not re-run the sampler")
    add_common(parser)  # --config/--set change the recorded config (what-if); seeds stay recorded


# What a what-if may change: the sampler and the controller (and which of them, by method or
# preset). Task, scene, policy, perception and VLM keys would replay another episode than the
# recorded one, so they are refused.
WHAT_IF_SECTIONS = ("steering", "controller")
WHAT_IF_KEYS = ("method", "preset")


def check_what_if(overrides: list[str], config_file: str | None) -> None:
    """Refuse ``--set`` keys (and ``--config`` top-level keys) that are not sampler/controller
    options: a replay re-decides the recorded moments, it cannot change the world or the task."""
    from vls.config import load_yaml, parse_override

    keys = [".".join(parse_override(text)[0]) for text in overrides]
    if config_file:
        data = load_yaml(config_file)
        keys += [k if k not in WHAT_IF_SECTIONS or isinstance(v, dict) else f"{k}=<not a mapping>"
                 for k, v in data.items()]
    for key in keys:
        head = key.split(".", 1)[0]
        if key in WHAT_IF_KEYS or (head in WHAT_IF_SECTIONS and key != head):
            continue
        if head in WHAT_IF_SECTIONS and config_file and key == head:
            continue
        raise ValueError(f"replay what-ifs change only sampler and controller options "
                         f"(steering.*, controller.*, method, preset); {key!r} would change the "
                         "recorded episode itself: use vls run for it")


def _episodes(path: Path) -> list[Path]:
    if (path / "recording.h5").exists() or path.suffix == ".h5":
        return [path]
    found = sorted(p.parent for p in path.glob("episodes/*/recording.h5"))
    if not found:
        raise FileNotFoundError(f"{path} holds no recording.h5 nor episodes/*/recording.h5; "
                                "pass an episode folder written by vls run")
    return found


def run(args: argparse.Namespace) -> int:
    from vls.commands.checks import check_device
    from vls.recording import RecordingError
    from vls.replay import replay_episode, write_replay

    if args.no_check and args.rerun is None:
        raise ValueError("--no-check only applies with --rerun (export without re-running the sampler)")
    if args.rerun is not None:
        import importlib.util

        if importlib.util.find_spec("rerun") is None:
            raise ValueError("--rerun needs rerun-sdk: pip install 'vls[rerun]' (or pip install rerun-sdk)")
    check_what_if(args.overrides, args.config)
    check_device(args.device)
    root = Path(args.episode_dir)
    if not root.exists():
        raise FileNotFoundError(f"{root} does not exist; pass an episode folder written by vls run")
    episodes = _episodes(root)
    several = len(episodes) > 1
    results = []
    for ep in episodes:
        folder = ep.parent if ep.suffix == ".h5" else ep
        try:
            if args.rerun is not None:
                from vls.rerun_export import export_rerun

                target = Path(args.rerun) if args.rerun else folder / "episode.rrd"
                if several and args.rerun:
                    target = target.with_name(f"{target.stem}_{folder.name}{target.suffix}")
                print(f"rerun: {export_rerun(ep, target)}")
                if args.no_check:
                    continue
            result = replay_episode(ep, args.overrides, device=args.device, config_file=args.config)
        except RecordingError as exc:
            print(f"vls replay: error: {exc}")
            return 2
        out_dir = Path(args.out) / folder.name if (args.out and several) else Path(args.out or folder)
        path = write_replay(result, out_dir / "replay.json")
        results.append(result)
        line = (f"{folder}: {'identical' if result['identical'] else 'DIFFERENT'}, "
                f"max |Δaction| {result['max_abs_action_diff']:.3g} over {result['chunks']} chunks")
        if result.get("summary"):
            s = result["summary"]
            line += (f"; what-if: {s['chunks_changed']} chunk(s) changed, mean reward "
                     f"{s['mean_reward_recorded']:.4f} -> {s['mean_reward_new']:.4f}")
        print(line + f"  [{path}]")
    if several and results:
        agg = {"episodes": len(results), "identical": sum(r["identical"] for r in results),
               "max_abs_action_diff": max(r["max_abs_action_diff"] for r in results),
               "chunks": sum(r["chunks"] for r in results), "overrides": list(args.overrides)}
        target = Path(args.out or root) / "replay_summary.json"
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(agg, indent=2))
        print(f"\n{agg['identical']}/{agg['episodes']} episodes identical, {agg['chunks']} chunks, "
              f"max |Δaction| {agg['max_abs_action_diff']:.3g}  [{target}]")
    exact = not (args.overrides or args.config)
    return 0 if (not exact or all(r["identical"] for r in results)) else 1

"""``vls perceive``: one seeded scene -> labeled 3-D keypoints and the image a VLM is shown."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from vls.cli import add_common

logger = logging.getLogger(__name__)

HELP = "perceive one scene: labeled 3-D keypoints and an annotated image"
DESCRIPTION = """\
Build the task's scene (task, perturbation, seed), render its cameras and run the perception
pipeline of VLS Appendix B.1: segment the objects (oracle = simulator segmentation, classical =
table-plane removal + color/shape naming, sam = a local Segment Anything checkpoint), back-project
their depth, cluster per-object features into keypoints, filter them to the workspace and merge
near ones. Writes to --out:

  keypoints.json  {"keypoints": [[x,y,z],...], "labels": [...], "pixels": [[u,v],...],
                   "objects": {name: MuJoCo body}, "centres": {name: [x,y,z]}}
                  (a centre is the object's estimated middle; keypoints are surface points;
                  "pixels" are the marker centres in annotated.png, which upscales the
                  camera render to ~640 px wide: render pixel = (pixel + 0.5) / scale - 0.5)
  annotated.png   the first camera's RGB with numbered keypoint markers and a legend below
                  (index range -> object name)
  scene.xml       the tabletop's model (mujoco.mj_saveLastXML), objects at their reset poses;
  scene.mjb       instead, for worlds built by a benchmark (LIBERO): the compiled model
                  (mujoco.MjModel.from_binary_path)
  state.json      {"qpos", "qvel", ...}: load the scene, set qpos, mj_forward -> the same scene
  config.yaml     the resolved PerceptionConfig

Options of the pipeline: --config FILE (a path or a bundled preset: perception_classical.yaml,
perception_fused.yaml) and --set KEY=VALUE (e.g. --set cameras=[front,wrist] --set
merge_radius=0.03). Exit code 2 with a one-line reason on bad input (unknown object, no table in
view, empty depth).

examples:
  vls perceive --task touch_cube --perturbation position --seed 3 --out out/perceive
  vls perceive --task place_cube --seed 0 --segmenter classical --width 640 --height 480
  vls perceive --task libero_spatial/3 --perturbation swap --seed 10
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="task name, e.g. touch_cube, place_cube, libero_spatial/3 or libero_goal/0")
    parser.add_argument("--perturbation", default="none",
                        help="OOD perturbation: the tabletop's none, position, distractor, swap, color; "
                             "LIBERO-PRO's swap, object, lan, task, env (default none)")
    parser.add_argument("--segmenter", choices=["oracle", "classical", "sam"], default=None,
                        help="segmenter (default: the config's, oracle)")
    parser.add_argument("--objects", nargs="+", default=None, metavar="NAME",
                        help='objects to ground, e.g. --objects "red cube" "green plate" (default: all)')
    parser.add_argument("--width", type=int, default=None, help="render width (default 320)")
    parser.add_argument("--height", type=int, default=None, help="render height (default 240)")
    parser.add_argument("--print-config", action="store_true",
                        help="print the resolved options and exit")
    add_common(parser, out="outputs/perceive")


def resolve_config(args: argparse.Namespace):
    """PerceptionConfig from defaults <- --config <- --set <- the dedicated flags."""
    from perception.pipeline import PerceptionConfig
    from vls.config import build_config

    overrides = list(args.overrides)
    for flag, key in (("segmenter", "segmentation.name"), ("width", "width"), ("height", "height")):
        value = getattr(args, flag)
        if value is not None:
            overrides.append(f"{key}={value}")
    overrides.append(f"seed={args.seed}")
    return build_config(PerceptionConfig, _config_file(args.config), overrides)


def _config_file(text: str | None) -> Path | None:
    """A path, or the name of a bundled preset such as perception_classical.yaml."""
    if text is None or Path(text).exists():
        return None if text is None else Path(text)
    from vls.resources import config_path

    try:
        return config_path(text)
    except FileNotFoundError:
        raise FileNotFoundError(f"config file {text} does not exist (nor as a bundled configs/{text})") from None


def write_scene(world, out: Path, task: str, perturbation: str) -> None:
    """The scene as loaded, with its state: ``scene.xml`` (mujoco.mj_saveLastXML, objects at their
    reset poses) for a world that writes its own MJCF (the tabletop), else ``scene.mjb`` (the
    compiled model, ``mujoco.MjModel.from_binary_path``: LIBERO's comes out of robosuite), and
    ``state.json`` (qpos, qvel, ...)."""
    import mujoco

    if hasattr(world, "scene_xml"):
        model = mujoco.MjModel.from_xml_string(world.scene_xml())  # makes it the "last loaded XML"
        if model.nq != world.model.nq:
            raise RuntimeError(f"scene.xml has nq={model.nq}, the world has nq={world.model.nq}")
        mujoco.mj_saveLastXML(str(out / "scene.xml"), model)
        state = dict(world.get_state())
    else:
        mujoco.mj_saveModel(world.model, str(out / "scene.mjb"), None)
        state = {k: v.tolist() for k, v in world.physics_state().items() if k in ("qpos", "qvel", "ctrl")}
    state.update(task=task, perturbation=perturbation)
    (out / "state.json").write_text(json.dumps(state, indent=1))


def format_table(kp, pixels=None) -> str:
    """One line per keypoint; ``pixels`` (default the render's) are the (u, v) columns."""
    pixels = kp.pixels if pixels is None else pixels
    lines = [f"{'#':>3}  {'object':<16} {'x':>7} {'y':>7} {'z':>7}  {'u':>4} {'v':>4}"]
    for i, (x, label, px) in enumerate(zip(kp.xyz, kp.labels, pixels, strict=True)):
        lines.append(f"{i:>3}  {label:<16} {x[0]:7.3f} {x[1]:7.3f} {x[2]:7.3f}  {px[0]:4d} {px[1]:4d}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from perception.annotate import annotate, annotation_scale, image_pixels, save_png
    from perception.pipeline import perceive_env
    from sim import make_world
    from vls.config import save_config

    cfg = resolve_config(args)
    if args.print_config:
        import yaml

        from vls.config import to_dict

        print(yaml.safe_dump(to_dict(cfg), sort_keys=False), end="")
        return 0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    world = make_world(args.task, args.perturbation, args.seed)
    try:
        kp, frames = perceive_env(world, cfg, objects=args.objects)
        rgb = frames[kp.camera]["rgb"]
        scale = annotation_scale(rgb.shape[1])
        image = annotate(rgb, kp.pixels, scale=scale, labels=list(kp.labels))
        doc = kp.to_json()
        doc["pixels"] = image_pixels(kp.pixels, scale).tolist()  # the PNG's, not the render's
        (out / "keypoints.json").write_text(json.dumps(doc, indent=1))
        save_png(image, out / "annotated.png")
        write_scene(world, out, args.task, args.perturbation)
        save_config(cfg, out / "config.yaml")
    finally:
        world.close()
    print(format_table(kp, doc["pixels"]))  # annotated.png's coordinates, as in keypoints.json
    print(f"{len(kp)} keypoints on {len(kp.objects)} objects ({cfg.segmentation.name} segmenter, "
          f"{kp.timings['total'] * 1000:.0f} ms) -> {out}")
    for name, reason in kp.missing.items():
        print(f"missing {name!r}: {reason}")
    return 0

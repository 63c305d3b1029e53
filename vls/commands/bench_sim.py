"""``vls bench sim``: speed of the world, physics steps per second and render milliseconds.

``vls bench sim [--task T] [--steps N] [--frames N]`` prints and writes DIR/sim_bench.json:
``{"physics_steps_per_s", "control_steps_per_s", "render_ms": {"rgb", "depth", "seg",
"raycast_depth_seg"}, "width", "height", "gl"}`` (medians over frames; shadows off, as for
perception renders).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

HELP = "physics steps per second and render ms per frame of the tabletop world"


def benchmark(task: str = "place_cube", perturbation: str = "none", steps: int = 200,
              frames: int = 30, width: int = 320, height: int = 240, seed: int = 0) -> dict:
    """Time ``steps`` control steps (each 50 physics steps) and ``frames`` renders per modality."""
    from sim import make_env
    from sim.render import RenderBackendError

    env = make_env(task, perturbation=perturbation, seed=seed)
    rng = np.random.default_rng(seed)
    q0 = env.arm_qpos()
    actions = [np.r_[q0 + rng.normal(0, 0.05, 7), rng.uniform()] for _ in range(steps)]
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    dt = time.perf_counter() - t0
    result = {
        "task": task, "width": width, "height": height,
        "control_steps_per_s": steps / dt,
        "physics_steps_per_s": steps * env.n_substeps / dt,
        "render_ms": {},
    }
    try:
        env.render("front", width, height)                 # warm-up: context + uploads
        result["gl"] = True
        for modality in ("rgb", "depth", "seg"):
            times = []
            for _ in range(frames):
                t0 = time.perf_counter()
                env.render("front", width, height, modalities=(modality,))
                times.append(time.perf_counter() - t0)
            result["render_ms"][modality] = 1e3 * float(np.median(times))
    except RenderBackendError as err:
        result["gl"] = False
        result["gl_error"] = str(err)
    from sim.render import render_raycast

    cam = env.camera("front", width, height)
    times = []
    for _ in range(max(3, frames // 5)):
        t0 = time.perf_counter()
        render_raycast(env.model, env.data, cam, modalities=("depth", "seg"))
        times.append(time.perf_counter() - t0)
    result["render_ms"]["raycast_depth_seg"] = 1e3 * float(np.median(times))
    env.close()
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", default="place_cube")
    parser.add_argument("--perturbation", default="none")
    parser.add_argument("--steps", type=int, default=200, help="control steps timed (default 200)")
    parser.add_argument("--frames", type=int, default=30, help="renders per modality (default 30)")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)


def run(args: argparse.Namespace) -> int:
    for name in ("steps", "frames", "width", "height"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be >= 1, got {getattr(args, name)}")
    result = benchmark(args.task, args.perturbation, args.steps, args.frames, args.width, args.height,
                       seed=args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(result, indent=2)
    (out / "sim_bench.json").write_text(text + "\n")
    print(text)
    print(f"-> {out / 'sim_bench.json'}")
    return 0

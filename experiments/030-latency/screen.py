"""Offline screen of steering schedules: one steered chunk from an episode's first observation,
scored by the stage-1 reward the mock VLM's program gives (-squared distance of the EE path to the
target cube, m^2; the chosen particle), paired by seed against the default; and its wall time.

    .venv/bin/python experiments/030-latency/screen.py --task touch_cube --perturbation position \
        --policy diffusion --seeds 8 --out experiments/030-latency/screen_touch_position.json

Not an eval: one chunk, no closed loop. It ranks schedules before the (expensive) paired-seed
episodes in suites/*.yaml check the cheapest ones.
"""

import argparse
import json
import statistics
import time
from dataclasses import replace

import torch

from sim import make_env
from vls.commands.bench import TOUCH_RED
from vls.policies import load_policy
from vls.policies.adapters import JointToEETrajectory
from vls.steering import load_preset, steer

SCHEDULES = {  # name -> steering overrides on the tabletop preset
    "default (M=4 every step)": {},
    "M=1 (vls-no-mcmc)": {"mcmc_steps": 1},
    "M=4 last 30%": {"mcmc_window": [0.7, 1.0]},
    "M=4 last 20%": {"mcmc_window": [0.8, 1.0]},
    "M=4 first 30%": {"mcmc_window": [0.0, 0.3]},
    "M=4 first 20%": {"mcmc_window": [0.0, 0.2]},
    "M=4 middle 30-60%": {"mcmc_window": [0.3, 0.6]},
    "M=2 every step": {"mcmc_steps": 2},
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="touch_cube")
    ap.add_argument("--perturbation", default="position")
    ap.add_argument("--policy", default="diffusion")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--seed0", type=int, default=1000)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)
    from rewards import compile_program

    pol = load_policy(f"{args.policy}_{args.task}")
    adapter = JointToEETrajectory("cpu")
    preset, _ = load_preset("tabletop")
    names = args.only or list(SCHEDULES)
    rows = {n: {"reward": [], "ms": []} for n in names}
    for k in range(args.seeds):
        seed = args.seed0 + k
        env = make_env(args.task, seed=seed, perturbation=args.perturbation)
        obs = env.reset(seed=seed)
        kp = torch.as_tensor(obs["objects"][obs["object_mask"] > 0][:, :3], dtype=torch.float32)
        prog = compile_program(TOUCH_RED, num_keypoints=kp.shape[0], horizon=pol.horizon)
        cond = pol.encode(obs)
        for n in names:  # interleaved: drift hits every schedule alike
            cfg = replace(preset, **SCHEDULES[n])
            t0 = time.perf_counter()
            res = steer(pol, cond, lambda tr, p=prog, k=kp: p.reward(1, k, tr), adapter, cfg,
                        generator=torch.Generator().manual_seed(seed))
            rows[n]["ms"].append(1e3 * (time.perf_counter() - t0))
            rows[n]["reward"].append(res.reward)
    base = rows[names[0]]["reward"]
    out = {"args": vars(args), "schedules": {n: SCHEDULES[n] for n in names}, "rows": {}}
    print(f"{'schedule':<26}{'median ms':>10}{'ratio':>7}{'mean R':>10}{'better':>7}{'worse':>6}")
    ms0 = statistics.median(rows[names[0]]["ms"])
    for n in names:
        r, ms = rows[n]["reward"], statistics.median(rows[n]["ms"])
        better = sum(a > b + 1e-6 for a, b in zip(r, base, strict=True))
        worse = sum(a < b - 1e-6 for a, b in zip(r, base, strict=True))
        out["rows"][n] = {**rows[n], "median_ms": ms, "mean_reward": statistics.mean(r),
                          "better_than_default": better, "worse_than_default": worse}
        print(f"{n:<26}{ms:>10.0f}{ms / ms0:>7.2f}{statistics.mean(r):>10.4f}{better:>7}{worse:>6}")
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()

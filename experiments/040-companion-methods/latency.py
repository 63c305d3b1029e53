"""Chunk latency of base, vls and the plug-ins side by side, interleaved round-robin.

    .venv/bin/python experiments/040-companion-methods/latency.py --task touch_cube --repeats 5 \
        --out outputs/methods_eval/latency_touch.json

One scene (``--seed``), one thread, the tabletop preset; each round samples one chunk with every
method in turn (so a change in the machine's load hits all methods alike) and the table gives
medians. Steered methods score the trusted torch twin of the touch program
(``vls.commands.bench.touch_reward_direct``: the first object's keypoint), at the controller's
full weight; the sandbox is left out so that only the samplers differ.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import torch

METHODS = ["base", "vls", "gpc", "gpc-vls", "hybrid", "hybrid-vls", "fm-steer", "vls-fm-select",
           "resvla", "resvla-vls"]


def main() -> int:
    from sim import make_env
    from vls.commands.bench import touch_reward_direct
    from vls.methods import plugin_sampler
    from vls.policies import load_policy
    from vls.policies.adapters import JointToEETrajectory
    from vls.run_config import build_run_config
    from vls.steering import resolve_method, steer

    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="touch_cube")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)
    methods = args.methods.split(",")
    env = make_env(args.task, seed=args.seed)
    obs = env.reset(seed=args.seed)
    kp = torch.as_tensor(obs["objects"][obs["object_mask"] > 0][:, :3], dtype=torch.float32)
    adapter = JointToEETrajectory("cpu")

    def reward_fn(traj):
        return touch_reward_direct(kp, traj)

    runs = {}
    for m in methods:
        cfg = build_run_config(None, [f"task={args.task}", f"method={m}"])
        policy = load_policy(cfg.checkpoint)
        s_cfg, _ = resolve_method(m, cfg.steering, cfg.controller)
        steered = s_cfg.guidance or s_cfg.fk or s_cfg.batch_size > 1
        runs[m] = (policy, plugin_sampler(cfg, policy), s_cfg, steered)
    ms: dict[str, list[float]] = {m: [] for m in methods}
    for r in range(args.repeats + 1):  # round 0 warms up
        for i, m in enumerate(methods):
            policy, plugin, s_cfg, steered = runs[m]
            gen = torch.Generator().manual_seed(1000 * r + i)
            t0 = time.perf_counter()
            cond = policy.encode(obs)
            kw = dict(guidance_weight=1.0, generator=gen, action_reward=None)
            rf, ad = (reward_fn, adapter) if steered else (None, None)
            if plugin is None:
                steer(policy, cond, rf, ad, s_cfg, **kw)
            else:
                plugin(policy, cond, rf, ad, s_cfg, obs=obs, index=2 * r, **kw)  # even: fm-steer proposes
            if r:
                ms[m].append(1000 * (time.perf_counter() - t0))
    base = statistics.median(ms["base"]) if "base" in ms else None
    vls = statistics.median(ms["vls"]) if "vls" in ms else None
    rows = [{"method": m, "ms_median": round(statistics.median(v), 1),
             "x_base": round(statistics.median(v) / base, 2) if base else None,
             "x_vls": round(statistics.median(v) / vls, 2) if vls else None} for m, v in ms.items()]
    out = {"task": args.task, "seed": args.seed, "repeats": args.repeats, "load_average": os.getloadavg(),
           "rows": rows, "ms": ms}
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
    print("| method | ms per chunk (median) | × base | × vls |\n|---|---|---|---|")
    for row in rows:
        print(f"| `{row['method']}` | {row['ms_median']} | {row['x_base']} | {row['x_vls']} |")
    print(f"load average {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

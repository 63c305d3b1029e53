"""GPC's test-time weight search (paper 000, Alg. 1) on tuning seeds.

    python -m vls.evaluation.gpc_search --task touch_cube --perturbation position --method gpc \\
        --episodes 6 --seed 500 --score valid --out outputs/gpc_search
    python -m vls.evaluation.gpc_search --task touch_cube --method gpc --score reward \\
        --episodes 6 --chunks 3 --seed 500 --out outputs/gpc_search_reward

Each weight of ``--grid`` (default the paper's 0.0 .. 1.0 by 0.1) runs ``--method`` (``gpc`` or
``gpc-vls``) with ``methods.gpc.weight`` set on seeds ``--seed``.. ``--seed + episodes - 1``;
the score is

- ``success``: the share of episodes that succeed on the instruction (the paper's score);
- ``valid``: the share that show the play data's behavior on *some* object (a cube touched, a
  cube placed on a plate), which is what an unsteered composition can improve;
- ``reward``: no success signal, no full rollouts: the mean first-stage reward of the
  instruction's reward program (the VLM's, as VLS would steer with) over the first ``--chunks``
  chunks of each episode, i.e. how far the composed prior alone goes towards what the
  instruction names. Cheap enough to run at test time on the scene itself.

Writes ``search.json`` ``{"best": w, "scores": {w: score}, ...}``. Use tuning seeds disjoint
from the evaluation seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from vls.methods.gpc import search_weight


def first_chunks_reward(cfg, seed: int, chunks: int) -> float:
    """Mean stage-1 reward of the first ``chunks`` executed chunks of an episode of ``cfg`` on
    ``seed``, scored with the instruction's reward program (asked for even when the method
    itself steers nothing)."""
    import torch

    from vls.agent import SteeredAgent
    from vls.run_config import chunk_seed
    from vls.runner import look_at, open_world, parts_for, with_world_workspace

    parts = parts_for(cfg)
    world = open_world(cfg, seed)
    try:
        cfg = with_world_workspace(cfg, world)
        agent = SteeredAgent(cfg, parts.policy, parts.vlm, world.action_space, device=parts.device,
                             want_program=True)
        start = agent.start(cfg.instruction or world.task.instruction, look_at(world, cfg),
                            dict(world.objects), dict(world.geom_to_object),
                            stage_image=lambda: None, look_again=lambda: look_at(world, cfg),
                            robot_base=world.robot_base)
        if agent.program is None:
            raise RuntimeError(f"no reward program for seed {seed}: {'; '.join(start.notes)}")
        obs, rewards = world.observation(), []
        for i in range(chunks):
            d = agent.act(obs, i, chunk_seed(seed, i))
            traj = torch.as_tensor(d.traj[None], dtype=torch.float32, device=parts.device)
            rewards.append(float(agent.program.reward(1, agent.kp_t, traj)[0]))
            for action in d.chunk[:agent.n_exec]:
                obs = world.step(agent.action_to_send(d, action, world.last_sent()))
        return sum(rewards) / len(rewards)
    finally:
        world.close()


def main(argv: list[str] | None = None) -> int:
    from sim.tasks import get_task
    from vls.run_config import build_run_config
    from vls.runner import run_episodes

    ap = argparse.ArgumentParser(prog="python -m vls.evaluation.gpc_search", description=__doc__.split("\n")[0])
    ap.add_argument("--task", default="touch_cube")
    ap.add_argument("--perturbation", default="none")
    ap.add_argument("--method", default="gpc", choices=["gpc", "gpc-vls"])
    ap.add_argument("--grid", default="0,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1")
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--seed", type=int, default=500)
    ap.add_argument("--score", choices=["success", "valid", "reward"], default="valid")
    ap.add_argument("--chunks", type=int, default=3, help="chunks per episode scored by --score reward")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    out = Path(args.out)
    task = get_task(args.task)

    def valid(episode: dict) -> bool:  # the play data's behavior on some object, as the task judges it
        return task.behavior_complete(episode.get("outcome") or {})

    grid = [float(w) for w in args.grid.split(",")]
    rows: dict[float, dict] = {}

    def score(w: float) -> float:
        weighted = [f"task={args.task}", f"perturbation={args.perturbation}", f"method={args.method}",
                    f"methods.gpc.weight={w}", "video.enabled=false"]
        if args.score == "reward":
            cfg = build_run_config(None, weighted + args.overrides)
            per_seed = [first_chunks_reward(cfg, args.seed + i, args.chunks) for i in range(args.episodes)]
            rows[w] = {"reward": per_seed, "n": len(per_seed)}
            return sum(per_seed) / len(per_seed)
        cfg = build_run_config(None, weighted + [f"episodes={args.episodes}", f"seed={args.seed}",
                                                 "record=false", *args.overrides])
        summary = run_episodes(cfg, out / f"w{w:.2f}", progress=False)
        eps = summary["episodes"]
        judged = [bool(e["success"]) if args.score == "success" else valid(e) for e in eps]
        rows[w] = {"success": sum(bool(e["success"]) for e in eps), "valid": sum(valid(e) for e in eps),
                   "n": len(eps), "chunk_ms_median": [e["chunk_ms_median"] for e in eps]}
        return sum(judged) / len(judged)

    best, scores = search_weight(score, grid)
    result = {"best": best, "scores": scores, "score": args.score, "rows": rows, "task": args.task,
              "perturbation": args.perturbation, "method": args.method, "seeds": [args.seed, args.seed + args.episodes - 1]}
    out.mkdir(parents=True, exist_ok=True)
    (out / "search.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({"best": best, "scores": scores}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Train the plug-ins' second models on the play data (``vls demos`` HDF5), on frozen features.

    python -m vls.methods.train hybrid-ar --data data/touch_cube/demos.hdf5 \\
        --base diffusion_touch_cube --out checkpoints/hybrid_ar_touch_cube --steps 1500 --seed 0
    python -m vls.methods.train fm-steer ...    # Q verifier (Eq. 7-8) + lite flow denoiser
    python -m vls.methods.train resvla ...      # DCT anchor + residual flow (Eq. 10)

Every window of every demo (observation at step i, actions i .. i+T-1) is encoded once by the
frozen base policy (``nets.features``) and its actions normalized by that policy; only the small
heads train. FM-Steer's transitions step ``n_action_steps`` control steps ahead within a demo;
the success reward 1 arrives in the chunk that reaches the demo's end (every demo succeeds).
"""

from __future__ import annotations

import argparse
import logging
import time

import torch
from torch.nn import functional as F

from vls.methods.nets import ARHead, FlowMLP, QNet, low_modes, save_head
from vls.methods.resvla import AnchorHead

logger = logging.getLogger(__name__)


def prepare(data: str, base_name: str, max_demos: int | None = None) -> dict:
    """Frozen features, normalized action windows and each window's place in its demo."""
    from vls.policies import load_policy
    from vls.policies.dataset import file_sha256, load_windows

    policy = load_policy(base_name)
    w = load_windows(data, policy.cfg, max_demos=max_demos)
    feats = []
    with torch.no_grad():
        for i in range(0, len(w), 2048):
            obs = {k: v[i: i + 2048] for k, v in w.obs.items()}
            feats.append(policy.encode(obs)[:, : policy.cfg.cond_dim])
        acts = policy.normalize(w.actions)
    d = w.demo_index
    first = torch.zeros_like(d)
    starts = torch.cat([torch.tensor([True]), d[1:] != d[:-1]])
    idx = torch.arange(len(d))
    first = torch.cummax(torch.where(starts, idx, torch.zeros_like(idx)), 0).values
    counts = torch.bincount(d)
    return {"feat": torch.cat(feats), "acts": acts, "pos": idx - first, "length": counts[d],
            "policy": policy, "data_sha256": file_sha256(data), "num_demos": w.num_demos}


def train_hybrid_ar(p: dict, steps: int, gen: torch.Generator, bins: int = 128, hidden: int = 256,
                    batch: int = 128, lr: float = 1e-3) -> tuple[dict, dict, list[float]]:
    pol = p["policy"]
    cfg = {"cond_dim": pol.cfg.cond_dim, "horizon": pol.horizon, "action_dim": pol.action_dim,
           "bins": bins, "hidden": hidden, "bound": 1.0}
    head = ARHead(cfg["cond_dim"], cfg["horizon"], cfg["action_dim"], bins=bins, hidden=hidden)
    opt = torch.optim.AdamW(head.parameters(), lr=lr)
    N, losses = len(p["acts"]), []
    for s in range(steps):
        i = torch.randint(0, N, (batch,), generator=gen)
        tok = head.tokenize(p["acts"][i])
        loss = F.cross_entropy(head.logits(p["feat"][i], tok).flatten(0, 2), tok.flatten())
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
        if s % 200 == 0:
            logger.info("step %d loss %.4f", s, loss)
    return cfg, {"head": head}, losses


def train_fm_steer(p: dict, steps: int, gen: torch.Generator, gamma: float = 0.9, alpha: float = 0.5,
                   ood_noise: float = 0.3, tau: float = 0.01, batch: int = 256, lr: float = 1e-3,
                   q_hidden: int = 256, lite_hidden: int = 256) -> tuple[dict, dict, list[float]]:
    from vls.methods.fm_steer import bellman_target, calibrated_regularizer, mc_return

    pol = p["policy"]
    T, D, n_exec = pol.horizon, pol.action_dim, pol.n_action_steps
    cfg = {"cond_dim": pol.cfg.cond_dim, "horizon": T, "action_dim": D, "q_hidden": q_hidden,
           "lite_hidden": lite_hidden, "gamma": gamma, "alpha": alpha, "ood_noise": ood_noise,
           "n_exec": n_exec, "target_tau": tau}
    q = QNet(cfg["cond_dim"], T, D, hidden=q_hidden)
    q_bar = QNet(cfg["cond_dim"], T, D, hidden=q_hidden)
    q_bar.load_state_dict(q.state_dict())
    q_bar.requires_grad_(False)
    lite = FlowMLP(cfg["cond_dim"], T, D, hidden=lite_hidden)
    opt = torch.optim.AdamW(list(q.parameters()) + list(lite.parameters()), lr=lr)
    feat, acts, pos, length = p["feat"], p["acts"], p["pos"], p["length"]
    N, losses = len(acts), []
    done_all = pos + n_exec >= length
    nxt_all = torch.where(done_all, torch.arange(N), torch.arange(N) + n_exec)
    q_mu_all = mc_return(length - pos, n_exec, gamma)
    for s in range(steps):
        i = torch.randint(0, N, (batch,), generator=gen)
        c, a, done = feat[i], acts[i], done_all[i]
        with torch.no_grad():
            target = bellman_target(done.float(), done, q_bar(feat[nxt_all[i]], acts[nxt_all[i]]), gamma)
        q_data = q(c, a)
        td = 0.5 * (q_data - target).pow(2).mean()
        noisy = a + ood_noise * torch.randn(a.shape, generator=gen)
        other = acts[torch.randint(0, N, (batch,), generator=gen)]
        q_ood = torch.stack([q(c, noisy), q(c, other)], dim=1)
        reg = calibrated_regularizer(q_ood, q_mu_all[i][:, None], q_data)
        eps = torch.randn(a.shape, generator=gen)
        t = torch.rand(batch, generator=gen)
        x_t = t[:, None, None] * a + (1 - t[:, None, None]) * eps
        lite_loss = F.mse_loss(lite(x_t, t, c), a - eps)
        loss = td + alpha * reg + lite_loss
        opt.zero_grad()
        loss.backward()
        opt.step()
        with torch.no_grad():
            for pb, pq in zip(q_bar.parameters(), q.parameters(), strict=True):
                pb.lerp_(pq, tau)
        losses.append(float(loss))
        if s % 200 == 0:
            logger.info("step %d td %.4f reg %.4f lite %.4f", s, td, reg, lite_loss)
    return cfg, {"q": q, "lite": lite}, losses


def train_resvla(p: dict, steps: int, gen: torch.Generator, k: int = 4, sigma: float = 0.5,
                 lam_sem: float = 1.0, batch: int = 256, lr: float = 1e-3, anchor_hidden: int = 256,
                 flow_hidden: int = 512) -> tuple[dict, dict, list[float]]:
    pol = p["policy"]
    T, D = pol.horizon, pol.action_dim
    cfg = {"cond_dim": pol.cfg.cond_dim, "horizon": T, "action_dim": D, "k": k, "sigma": sigma,
           "lam_sem": lam_sem, "anchor_hidden": anchor_hidden, "flow_hidden": flow_hidden}
    anchor = AnchorHead(cfg["cond_dim"], T, D, k, hidden=anchor_hidden)
    flow = FlowMLP(cfg["cond_dim"] + T * D, T, D, hidden=flow_hidden)
    opt = torch.optim.AdamW(list(anchor.parameters()) + list(flow.parameters()), lr=lr)
    N, losses = len(p["acts"]), []
    for s in range(steps):
        i = torch.randint(0, N, (batch,), generator=gen)
        c, a = p["feat"][i], p["acts"][i]
        coeffs = anchor(c)
        sem = (coeffs - low_modes(a, k)).pow(2).sum((1, 2)).mean()  # ||μ - x_S||², Eq. 10
        mu = anchor.anchor(c).detach()
        eps = torch.randn(a.shape, generator=gen)
        t = torch.rand(batch, generator=gen)[:, None, None]
        w1 = (a - mu) / sigma  # the scaled residual the flow transports N(0, I) to
        w_t = t * w1 + (1 - t) * eps
        flow_loss = F.mse_loss(flow(w_t, t[:, 0, 0], torch.cat([c, mu.flatten(1)], dim=-1)), w1 - eps)
        loss = lam_sem * sem + flow_loss
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss))
        if s % 200 == 0:
            logger.info("step %d sem %.4f flow %.4f", s, sem, flow_loss)
    return cfg, {"anchor": anchor, "flow": flow}, losses


TRAINERS = {"hybrid-ar": train_hybrid_ar, "fm-steer": train_fm_steer, "resvla": train_resvla}


def main(argv: list[str] | None = None) -> int:
    from vls.policies.checkpoint import git_commit

    ap = argparse.ArgumentParser(prog="python -m vls.methods.train", description=__doc__.split("\n")[0])
    ap.add_argument("kind", choices=sorted(TRAINERS))
    ap.add_argument("--data", required=True)
    ap.add_argument("--base", required=True, help="frozen base policy whose features the head reads")
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--max-demos", type=int, default=None)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    t0, c0 = time.time(), time.process_time()
    p = prepare(args.data, args.base, args.max_demos)
    logger.info("%d windows from %d demos encoded in %.1f s", len(p["acts"]), p["num_demos"], time.time() - t0)
    cfg, modules, losses = TRAINERS[args.kind](p, args.steps, gen)
    wall, cpu = time.time() - t0, time.process_time() - c0
    tail = losses[-100:]
    prov = {"kind": args.kind, "data": args.data, "data_sha256": p["data_sha256"], "num_demos": p["num_demos"],
            "windows": len(p["acts"]), "base_policy": args.base, "steps": args.steps, "seed": args.seed,
            "threads": args.threads, "final_loss": sum(tail) / len(tail), "wall_s": round(wall, 1),
            "cpu_s": round(cpu, 1), "commit": git_commit(), "config": cfg}
    save_head(args.out, args.kind, args.base, cfg, modules, provenance=prov)
    logger.info("wrote %s: final loss %.4f, %.1f s wall, %.1f s CPU", args.out, prov["final_loss"], wall, cpu)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

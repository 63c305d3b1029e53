"""The steering loop on the analytic toy: mode selection, zero-reward identity, FK tilt, guards."""

import math
from dataclasses import replace

import pytest
import torch

from vls.steering import SteeringConfig, steer
from vls.steering.guidance import guidance_correction
from vls.steering.repulsion import mean_pairwise_distance, repulsion
from vls.steering.resampling import effective_sample_size
from vls.steering.sampler import action_bound, transition
from vls.steering.toy import GaussianMixturePolicy, PlanarTrajectory, tilted_mixture

MEANS, STDS, WEIGHTS = [[-0.5, 0.0], [0.5, 0.0]], [0.1, 0.1], [0.8, 0.2]
TARGET = torch.tensor([0.5, 0.0, 0.0])
ADAPTER = PlanarTrajectory()


def favor_minority(traj):
    """Reward of the paper's form: minus the mean squared distance to the x > 0 mode."""
    return -((traj - TARGET) ** 2).sum(-1).mean(-1)


def zero_reward(traj):
    return torch.zeros(traj.shape[0])


def toy(kind, means=MEANS, stds=STDS, weights=WEIGHTS):
    return GaussianMixturePolicy(means, stds, weights, kind=kind)


def run(pol, cfg, reward_fn=favor_minority, lam=None, seed=0, weight=1.0):
    """One steered chunk; ``lam`` (when given) is λ itself, set as ``lambda_max`` at weight 1."""
    cfg = cfg if lam is None else replace(cfg, lambda_max=lam)
    return steer(pol, pol.encode(), reward_fn, ADAPTER, cfg, guidance_weight=weight,
                 generator=torch.Generator().manual_seed(seed))


def share_in_mode(pol, cfg, lam, chunks=10, reward_fn=favor_minority):
    parts = [run(pol, cfg, reward_fn, lam, seed=s).particles[:, 0, 0] for s in range(chunks)]
    return (torch.cat(parts) > 0).float().mean().item()


@pytest.mark.parametrize("kind,lam", [("diffusion", 10.0), ("flow", 3.0)])
def test_steering_moves_particles_into_the_rewarded_mode(kind, lam):
    pol = toy(kind)
    plain = SteeringConfig(batch_size=20, guidance=False, fk=False, rbf=False, mcmc_steps=1)
    prior_share = share_in_mode(pol, plain, 0.0)
    steered_share = share_in_mode(pol, SteeringConfig(batch_size=20), lam)
    assert prior_share < 0.3  # the mode holds 20% of the prior
    assert steered_share >= 0.95


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
@pytest.mark.parametrize("score_on", ["noisy", "x0"])
def test_zero_reward_changes_nothing_bit_for_bit(kind, score_on):
    pol = toy(kind)
    steered = SteeringConfig(batch_size=8, num_steps=6, rbf=False, mcmc_steps=2, score_on=score_on)
    plain = replace(steered, guidance=False, fk=False)
    a = run(pol, steered, zero_reward, lam=50.0)
    b = run(pol, plain, zero_reward)
    assert torch.equal(a.particles, b.particles) and torch.equal(a.chunk, b.chunk)
    assert a.trace["num_resamples"] == 0 and not a.trace["guidance_disabled"]


def test_same_seed_same_chunk_other_seed_other_chunk():
    pol = toy("diffusion")
    cfg = SteeringConfig(batch_size=8, num_steps=5)
    a, b, c = run(pol, cfg, seed=3), run(pol, cfg, seed=3), run(pol, cfg, seed=4)
    assert torch.equal(a.particles, b.particles) and a.best_index == b.best_index
    assert not torch.equal(a.particles, c.particles)


LINEAR_C = torch.tensor([2.0, 0.0, 0.0])


def linear_reward(traj):
    return (traj * LINEAR_C).sum(-1).mean(-1)


@pytest.mark.parametrize("kind,noise", [("diffusion", 1.0), ("flow", 0.1)])
@pytest.mark.parametrize("method", ["multinomial", "systematic"])
def test_fk_alone_reproduces_the_reward_tilted_distribution(kind, noise, method):
    means, stds, weights = [[-0.5, 0.0], [0.5, 0.0]], [0.2, 0.2], [0.8, 0.2]
    pol = toy(kind, means, stds, weights)
    tm, ts, tw = tilted_mixture(torch.tensor(means), torch.tensor(stds), torch.tensor(weights),
                                LINEAR_C[:2])
    want_mean = (tw * tm[:, 0]).sum().item()                                     # 0.229
    want_pos = sum(tw[j] * 0.5 * (1 + math.erf(tm[j, 0] / (ts[j] * math.sqrt(2))))
                   for j in range(2)).item()                                     # 0.654
    cfg = SteeringConfig(batch_size=2000, num_steps=50, guidance=False, rbf=False, mcmc_steps=1,
                         resample=method, eta=noise, flow_noise=noise, clip_x0=None,
                         clip_output=None)
    means_hat, pos_hat = [], []
    for seed in range(4):
        res = run(pol, cfg, linear_reward, seed=seed)
        x, w = res.particles[:, 0, 0].double(), res.weights.double()
        means_hat.append((w * x).sum().item())
        pos_hat.append((w * (x > 0)).sum().item())
        assert res.trace["num_resamples"] >= 1
    assert abs(sum(pos_hat) / 4 - want_pos) < 0.04      # prior share is 0.2
    assert abs(sum(means_hat) / 4 - want_mean) < 0.05   # prior mean is -0.3


@pytest.mark.parametrize("potential", ["difference", "immediate"])
def test_weights_are_carried_over_steps_that_do_not_resample(potential):
    pol = toy("flow")
    seen = []

    def spy(traj):
        r = favor_minority(traj)
        seen.append(r.detach().clone())
        return r

    tau = 0.7
    cfg = SteeringConfig(batch_size=6, num_steps=5, guidance=False, rbf=False, mcmc_steps=1,
                         fk_tau=tau, fk_potential=potential, ess_threshold=0.0)  # never resample
    res = run(pol, cfg, spy)
    assert len(seen) == 5 + 1 and res.trace["num_resamples"] == 0
    steps = torch.stack(seen)
    cum = steps.cumsum(0) if potential == "immediate" else steps
    torch.testing.assert_close(res.weights, torch.softmax(cum[-1] / tau, 0))
    for k in range(5):  # ESS of every step is that of the weights accumulated so far
        assert res.trace["ess"][k].item() == pytest.approx(
            effective_sample_size(cum[k] / tau).item(), rel=1e-5)


def test_resampling_happens_and_is_traced():
    pol = toy("diffusion")
    cfg = SteeringConfig(batch_size=16, num_steps=8, guidance=False, rbf=False, mcmc_steps=1,
                         fk_tau=0.05, resample="systematic")
    res = run(pol, cfg)
    tr = res.trace
    assert tr["num_resamples"] >= 1
    assert set(tr) >= {"time", "reward_mean", "reward_max", "ess", "lambda", "guidance_norm",
                       "repulsion_norm", "resampled", "guidance_disabled"}
    assert all(v.shape == (8,) for k, v in tr.items() if k not in ("guidance_disabled",
                                                                   "num_resamples"))
    assert (tr["ess"][tr["resampled"]] < 8).all()
    every = run(pol, replace(cfg, resample_trigger="interval", resample_interval=2))
    assert every.trace["resampled"].tolist() == [False, True] * 4


def test_flow_fk_needs_a_stochastic_sampler():
    pol = toy("flow")
    with pytest.raises(ValueError, match="flow_noise"):
        run(pol, SteeringConfig(batch_size=4, flow_noise=0.0, mcmc_steps=1))
    with pytest.raises(ValueError, match="eta"):
        run(toy("diffusion"), SteeringConfig(batch_size=4, eta=0.0, mcmc_steps=1))
    run(pol, SteeringConfig(batch_size=4, num_steps=3, flow_noise=0.0, mcmc_steps=2))  # MCMC noise
    run(pol, SteeringConfig(batch_size=4, num_steps=3, flow_noise=0.0, fk=False))


@pytest.mark.parametrize("kind,time", [("diffusion", 50), ("flow", 0.5)])
@pytest.mark.parametrize("kernel", ["paper", "median"])
def test_a_repulsive_step_spreads_the_particles(kind, time, kernel):
    pol = toy(kind, [[0.0, 0.0]], [0.05], [1.0])  # one narrow mode: particles crowd together
    x = 0.3 * torch.randn(10, 1, 2, generator=torch.Generator().manual_seed(0))
    cfg = SteeringConfig(eta=0.0, flow_noise=0.0)
    out = pol.model_output(x, time, None)
    nxt = 49 if kind == "diffusion" else 0.6
    plain = transition(pol, x, out, time, nxt, cfg, None)
    rep = guidance_correction(pol, time, repulsion(x, kernel=kernel), 0.05)
    pushed = transition(pol, x, out + rep, time, nxt, cfg, None)
    assert mean_pairwise_distance(pushed) > mean_pairwise_distance(plain)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_repulsion_acts_early_only_and_is_zero_when_off(kind):
    pol = toy(kind, [[0.0, 0.0]], [0.05], [1.0])
    seen: dict[bool, list] = {True: [], False: []}
    original = pol.model_output

    def spread_at_each_call(x, time, cond):
        seen[flag].append(mean_pairwise_distance(x).item())
        return original(x, time, cond)

    pol.model_output = spread_at_each_call
    cfg = SteeringConfig(batch_size=10, num_steps=10, guidance=False, fk=False, mcmc_steps=1,
                         rbf_coef=0.5, rbf_early_fraction=0.3)
    results = {}
    for flag in (True, False):
        results[flag] = run(pol, replace(cfg, rbf=flag), zero_reward)
    on, off = seen[True], seen[False]
    assert on[0] == off[0]  # same initial noise
    if kind == "flow":  # (diffusion's first steps are dominated by the x̂0 clip at ᾱ_K ≈ 0)
        assert all(a > b for a, b in zip(on[1:4], off[1:4], strict=True))
    norms = results[True].trace["repulsion_norm"]
    assert (norms[:3] > 0).all() and (norms[3:] == 0).all()
    assert (results[False].trace["repulsion_norm"] == 0).all()
    assert not torch.equal(results[True].particles, results[False].particles)


def test_nan_reward_for_some_particles_disables_guidance_for_the_chunk(caplog):
    pol = toy("diffusion")
    calls = []

    def flaky(traj):
        calls.append(1)
        r = favor_minority(traj)
        return torch.where(torch.arange(len(r)) == 3, torch.nan, r) if len(calls) == 3 else r

    cfg = SteeringConfig(batch_size=8, num_steps=6, mcmc_steps=1)
    with caplog.at_level("WARNING"):
        res = run(pol, cfg, flaky, lam=5.0)
    assert res.trace["guidance_disabled"] and res.warnings
    assert "particle(s) [3]" in caplog.text
    lam = res.trace["lambda"]
    assert (lam[:2] == 5.0).all() and (lam[2:] == 0).all()  # off from the failing step on
    assert torch.isfinite(res.chunk).all() and res.chunk.shape == (1, 2)


def test_reward_that_always_raises_still_returns_a_chunk():
    pol = toy("flow")

    def broken(traj):
        raise IndexError("keypoints[7] out of range")

    res = run(pol, SteeringConfig(batch_size=5, num_steps=4), broken)
    assert res.trace["guidance_disabled"]
    assert torch.isnan(res.rewards).all() and 0 <= res.best_index < 5
    assert torch.isfinite(res.particles).all()


def test_mcmc_inner_updates_call_the_policy_m_times_per_step():
    pol = toy("diffusion")
    counts = []
    original = pol.model_output

    def counting(x, time, cond):
        counts.append(time)
        return original(x, time, cond)

    pol.model_output = counting
    run(pol, SteeringConfig(batch_size=4, num_steps=5, mcmc_steps=3, rbf=False))
    assert len(counts) == 15 and counts[:3] == [counts[0]] * 3
    counts.clear()
    run(pol, SteeringConfig(batch_size=4, num_steps=5, rbf=False))  # auto: 4 for diffusion
    assert len(counts) == 20


def test_guidance_weight_scales_lambda_max_and_zero_skips_the_gradient():
    pol = toy("flow")
    cfg = SteeringConfig(batch_size=4, num_steps=4, lambda_max=7.0, fk=False, rbf=False)
    assert (run(pol, cfg).trace["lambda"] == 7.0).all()             # default weight 1: λ_max
    assert (run(pol, cfg, weight=0.25).trace["lambda"] == 0.25 * 7.0).all()
    calls = []

    def spy(traj):
        calls.append(traj.requires_grad)
        return favor_minority(traj)

    res = run(pol, cfg, spy, weight=0.0)
    assert calls == [False] and (res.trace["lambda"] == 0).all()  # only the final selection
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match="guidance_weight"):
            run(pol, cfg, weight=bad)


def test_select_best_and_sample():
    pol = toy("diffusion")
    cfg = SteeringConfig(batch_size=12, num_steps=5, guidance=False, fk=False, rbf=False,
                         mcmc_steps=1)
    best = run(pol, cfg)
    assert best.best_index == int(torch.argmax(best.rewards))
    torch.testing.assert_close(best.chunk, best.particles[best.best_index])
    picks = {run(pol, replace(cfg, select="sample"), seed=s).best_index for s in range(8)}
    assert len(picks) > 1
    base = run(pol, replace(cfg, batch_size=1), None)
    assert base.best_index == 0 and base.particles.shape == (1, 1, 2)
    with pytest.raises(ValueError, match="reward_fn"):
        run(pol, cfg, None)


def push_every_channel_up(traj):
    return traj[..., :2].sum(-1).mean(-1)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_the_gripper_channel_has_its_own_bound(kind):
    """A reward pulling both toy channels up: the arm channel stops at clip_output, beyond the
    data's ±1, the last (gripper) channel at clip_gripper; without clip_gripper it follows the arm."""
    pol = toy(kind)
    cfg = SteeringConfig(batch_size=8, num_steps=6, fk=False, rbf=False, mcmc_steps=1,
                         clip_x0=2.0, clip_output=2.0, clip_gripper=1.0)
    top = run(pol, cfg, push_every_channel_up, lam=1e4).particles.amax(dim=(0, 1))
    assert 1.5 < top[0] <= 2.0 and 0.99 < top[1] <= 1.0
    same = run(pol, replace(cfg, clip_gripper=None), push_every_channel_up, lam=1e4)
    assert same.particles[..., 1].max() > 1.5


def test_action_bound_per_channel():
    cfg = SteeringConfig(clip_gripper=1.0)
    x = torch.zeros(2, 4, 3)
    assert action_bound(2.0, cfg, x).tolist() == [2.0, 2.0, 1.0]
    assert action_bound(None, cfg, x).tolist() == [math.inf, math.inf, 1.0]
    assert action_bound(1.5, replace(cfg, clip_gripper=None), x).tolist() == [1.5, 1.5, 1.5]
    assert action_bound(None, replace(cfg, clip_gripper=None), x) is None


def test_step_plan_windows_and_per_step_counts():
    from vls.policies.schedulers import DiffusionSchedule, FlowSchedule
    from vls.steering.sampler import step_plan

    d = DiffusionSchedule()
    full = step_plan(SteeringConfig(), d, 10)
    assert [p.mcmc for p in full] == [4] * 10 and all(p.guide and p.fk for p in full)
    assert [p.repel for p in full] == [True] * 3 + [False] * 7          # rbf_early_fraction 0.3
    early = step_plan(SteeringConfig(mcmc_window=[0.0, 0.2]), d, 10)
    assert [p.mcmc for p in early] == [4, 4] + [1] * 8
    assert [p.mcmc for p in step_plan(SteeringConfig(mcmc_window=[0.0, 0.1]), d, 10)] == [4] + [1] * 9
    assert [p.mcmc for p in step_plan(SteeringConfig(mcmc_window=[0.0, 0.2]), FlowSchedule(), 10)] == [1] * 10
    late = step_plan(SteeringConfig(guidance_window=[0.5, 1.0], fk_window=[0.8, 1.0]), d, 10)
    assert [p.guide for p in late] == [False] * 5 + [True] * 5
    assert [p.fk for p in late] == [False] * 8 + [True] * 2
    counts = step_plan(SteeringConfig(mcmc_schedule=[3, 1, 1, 2]), d, 4)
    assert [p.mcmc for p in counts] == [3, 1, 1, 2]
    with pytest.raises(ValueError, match="one count per step"):
        step_plan(SteeringConfig(mcmc_schedule=[3, 1]), d, 4)
    for bad in ({"mcmc_window": [0.5, 0.2]}, {"guidance_window": [0.0]}, {"fk_window": [0, 1.5]},
                {"mcmc_schedule": [0, 1]}):
        with pytest.raises(ValueError):
            SteeringConfig(**bad)


def test_the_schedule_spends_network_passes_and_gradients_where_it_says():
    pol = toy("diffusion")
    counts, grads = [], []
    original = pol.model_output

    def counting(x, time, cond):
        counts.append(time)
        return original(x, time, cond)

    def reward(traj):
        grads.append(traj.requires_grad)
        return favor_minority(traj)

    pol.model_output = counting
    cfg = SteeringConfig(batch_size=4, num_steps=5, rbf=False, fk=False, mcmc_window=[0.0, 0.4])
    run(pol, cfg)
    assert len(counts) == 4 + 4 + 1 + 1 + 1                            # M = 4 on two of five steps
    counts.clear()
    res = run(pol, replace(cfg, mcmc_window=[0.0, 0.0], guidance_window=[0.6, 1.0]), reward)
    assert len(counts) == 5
    assert res.trace["lambda"].tolist() == [0.0, 0.0, 0.0, 100.0, 100.0]
    assert grads == [True, True, False]                                 # two guided steps, final


def test_default_windows_are_the_unscheduled_sampler_bit_for_bit():
    pol = toy("diffusion")
    cfg = SteeringConfig(batch_size=6, num_steps=5, mcmc_steps=2)
    a = run(pol, cfg, seed=4)
    b = run(pol, replace(cfg, mcmc_schedule=[2] * 5), seed=4)
    assert torch.equal(a.particles, b.particles) and a.best_index == b.best_index


def test_an_mcmc_window_changes_nothing_for_a_policy_without_mcmc():
    """The flow default is M = 1, so the tabletop preset's MCMC window leaves its chunks as they were."""
    pol = toy("flow")
    cfg = SteeringConfig(batch_size=6, num_steps=5)
    a, b = run(pol, cfg, seed=2), run(pol, replace(cfg, mcmc_window=[0.8, 1.0]), seed=2)
    assert torch.equal(a.particles, b.particles)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_a_given_prefix_is_kept_and_the_chunk_continues_its_mode(kind):
    """Overlapped execution: a chunk inpainted after a prefix from one mode of a bimodal prior
    starts with exactly that prefix and continues in the same mode; without it, half and half."""
    from vls.steering.toy import GaussianMixturePolicy

    means = [[[-1.0]] * 4, [[1.0]] * 4]                       # (J=2, T=4, D=1)
    pol = GaussianMixturePolicy(means, [0.1, 0.1], [0.5, 0.5], kind=kind, scale=2.0, offset=0.5)
    cfg = SteeringConfig(batch_size=200, num_steps=10, guidance=False, fk=False, rbf=False,
                         mcmc_steps=1, select="sample")
    prefix = torch.tensor([[-1.0], [-1.0]], dtype=torch.float64)  # mode 0's start (env units)
    gen = torch.Generator().manual_seed(0)
    res = steer(pol, pol.encode().double(), None, None, cfg, generator=gen, prefix=prefix)
    assert torch.equal(res.particles[:, :2], prefix.expand(200, -1, -1))
    continues = res.particles[:, 2:, 0].mean(-1)
    assert (continues < 0).float().mean() > 0.9   # replacement inpainting: 0.95 / 0.97 here
    free = steer(pol, pol.encode().double(), None, None, cfg, generator=gen).particles
    assert 0.35 < (free[:, :, 0].mean(-1) < 0).float().mean() < 0.65
    with pytest.raises(ValueError, match="prefix must be"):
        steer(pol, pol.encode().double(), None, None, cfg, generator=gen, prefix=torch.zeros(4, 1))

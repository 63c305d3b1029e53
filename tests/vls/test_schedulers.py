"""Time direction and exactness of the stateless schedulers (vls/policies/schedulers.py)."""

import math

import pytest
import torch

from vls.policies.schedulers import DiffusionSchedule, FlowSchedule


@pytest.fixture(autouse=True)
def _float64():
    old = torch.get_default_dtype()
    torch.set_default_dtype(torch.float64)
    yield
    torch.set_default_dtype(old)


def point_mass_eps(sched: DiffusionSchedule, a: torch.Tensor):
    """Exact ε-prediction for data concentrated at ``a``: ε = (x_k - sqrt(ᾱ_k) a) / sqrt(1-ᾱ_k)."""
    return lambda x, k: (x - math.sqrt(sched.alpha_bar(k)) * a) / math.sqrt(1 - sched.alpha_bar(k))


def test_diffusion_table_runs_from_clean_to_noise():
    s = DiffusionSchedule(100)
    ab = s.alpha_bars
    assert ab.shape == (101,) and ab[0] == 1.0
    assert torch.all(ab[1:] < ab[:-1]), "ᾱ_k must decrease with k (k = K is the noisiest)"
    assert s.alpha_bar(100) < 1e-4
    assert s.timesteps(10)[0] == 100 and s.timesteps(10)[-1] >= 1
    assert s.timesteps(10) == sorted(s.timesteps(10), reverse=True)
    assert s.timesteps(100) == list(range(100, 0, -1))
    with pytest.raises(ValueError, match="num_steps"):
        s.timesteps(101)


def test_add_noise_at_K_is_pure_noise_and_at_0_is_clean():
    s = DiffusionSchedule(100)
    g = torch.Generator().manual_seed(0)
    x0 = torch.full((4, 16, 8), 3.0)
    eps = torch.randn(x0.shape, generator=g)
    xK = s.add_noise(x0, eps, 100)
    assert torch.allclose(xK, eps, atol=3e-2), "x_K should be (almost) the noise itself"
    assert torch.equal(s.add_noise(x0, eps, 0), x0)
    ks = torch.tensor([0, 100, 0, 100])
    batched = s.add_noise(x0, eps, ks)
    assert torch.equal(batched[0], x0[0]) and torch.allclose(batched[1], eps[1], atol=3e-2)


def test_single_step_to_zero_with_exact_eps_recovers_x0():
    s = DiffusionSchedule(100)
    g = torch.Generator().manual_seed(1)
    x0 = torch.randn((3, 16, 8), generator=g)
    eps = torch.randn(x0.shape, generator=g)
    for k in (1, 37, 100):
        xk = s.add_noise(x0, eps, k)
        x_prev, x0_hat = s.step(xk, eps, k, 0)
        assert torch.allclose(x_prev, x0, atol=1e-9) and torch.allclose(x0_hat, x0, atol=1e-9)


@pytest.mark.parametrize("eta,num_steps", [(0.0, 10), (1.0, 100), (0.5, 25)])
def test_ddim_and_ddpm_loops_land_on_a_point_mass(eta, num_steps):
    s = DiffusionSchedule(100)
    g = torch.Generator().manual_seed(2)
    a = torch.randn((1, 16, 8), generator=g) * 0.5
    oracle = point_mass_eps(s, a)
    x = torch.randn((5, 16, 8), generator=g)
    ks = s.timesteps(num_steps)
    for i, k in enumerate(ks):
        k_next = ks[i + 1] if i + 1 < len(ks) else 0
        x, _ = s.step(x, oracle(x, k), k, k_next, noise=eta, generator=g)
    assert torch.allclose(x, a.expand_as(x), atol=1e-8)


def test_ddim_step_must_go_toward_clean():
    s = DiffusionSchedule(10)
    x = torch.zeros(2, 3)
    with pytest.raises(ValueError, match="k_next < k"):
        s.step(x, x, 3, 5)


def test_diffusion_renoise_matches_forward_marginal():
    s = DiffusionSchedule(100)
    g = torch.Generator().manual_seed(3)
    a = 0.7
    k_next, k = 20, 35
    n = 200_000
    x_next = s.add_noise(torch.full((n,), a), torch.randn(n, generator=g), k_next)
    x_k = s.renoise(x_next, k_next, k, generator=g)
    mean, std = x_k.mean().item(), x_k.std().item()
    assert mean == pytest.approx(math.sqrt(s.alpha_bar(k)) * a, abs=5e-3)
    assert std == pytest.approx(math.sqrt(1 - s.alpha_bar(k)), abs=5e-3)


def test_flow_grid_runs_from_noise_to_action():
    f = FlowSchedule()
    ts = f.times(4)
    assert ts == [0.0, 0.25, 0.5, 0.75, 1.0]
    a, eps = torch.ones(3), torch.zeros(3)
    assert torch.equal(f.interpolate(a, eps, 0.0), eps) and torch.equal(f.interpolate(a, eps, 1.0), a)
    with pytest.raises(ValueError, match="t < t_next"):
        f.step(a, a, 0.5, 0.25)


def test_euler_with_exact_velocity_of_a_point_mass_is_exact():
    f = FlowSchedule()
    g = torch.Generator().manual_seed(4)
    a = torch.randn((1, 16, 8), generator=g)
    x = torch.randn((6, 16, 8), generator=g)
    eps0 = x.clone()
    ts = f.times(7)
    for t, t_next in zip(ts[:-1], ts[1:], strict=True):
        v = (a - x) / (1 - t)  # exact velocity for data at a
        x, x1_hat = f.step(x, v, t, t_next)
        assert torch.allclose(x1_hat, a.expand_as(x), atol=1e-10)
        assert torch.allclose(x, t_next * a + (1 - t_next) * eps0, atol=1e-10)
    assert torch.allclose(x, a.expand_as(x), atol=1e-10)


def gaussian_velocity(m: float, s: float):
    """Exact rectified-flow velocity for 1-D data a ~ N(m, s²) on x_t = t a + (1-t) ε."""

    def v(x, t):
        var = t * t * s * s + (1 - t) ** 2
        a_hat = m + t * s * s / var * (x - t * m)
        return (a_hat - x) / (1 - t)

    return v


@pytest.mark.parametrize("noise", [0.0, 0.6, 1.0])
def test_stochastic_flow_sampler_keeps_the_marginals(noise):
    """Re-drawn noise must not change where samples end up: N(m, s²) for every η."""
    f = FlowSchedule()
    m, s = 1.5, 0.5
    v = gaussian_velocity(m, s)
    g = torch.Generator().manual_seed(5)
    x = torch.randn(100_000, generator=g)
    ts = f.times(200)
    for t, t_next in zip(ts[:-1], ts[1:], strict=True):
        x, _ = f.step(x, v(x, t), t, t_next, noise=noise, generator=g)
        var = t_next**2 * s * s + (1 - t_next) ** 2
        assert x.mean().item() == pytest.approx(t_next * m, abs=1e-2)
        assert x.std().item() == pytest.approx(math.sqrt(var), rel=2e-2)
    assert x.mean().item() == pytest.approx(m, abs=1e-2)
    assert x.std().item() == pytest.approx(s, rel=2e-2)


def test_flow_posterior_std_is_the_bayes_posterior():
    """q(x_{t'} | x_t, a) from q(x_{t'} | a) = N(t' a, (1-t')²) and the forward kernel to t."""
    f = FlowSchedule()
    for t, t_next in [(0.0, 0.1), (0.3, 0.35), (0.7, 0.9), (0.95, 0.99)]:
        r = t / t_next
        kernel_var = (1 - t) ** 2 - (r * (1 - t_next)) ** 2
        post_var = 1.0 / (1.0 / (1 - t_next) ** 2 + r * r / kernel_var)
        assert f.posterior_std(t, t_next) == pytest.approx(math.sqrt(post_var), rel=1e-12)


def test_stochastic_flow_sampler_decorrelates_copies():
    f = FlowSchedule()
    v = gaussian_velocity(0.0, 0.5)
    x = torch.zeros(2, 1000)  # two identical copies (as after resampling)
    g = torch.Generator().manual_seed(6)
    deterministic, _ = f.step(x, v(x, 0.3), 0.3, 0.4)
    stochastic, _ = f.step(x, v(x, 0.3), 0.3, 0.4, noise=0.5, generator=g)
    assert torch.equal(deterministic[0], deterministic[1])
    assert not torch.allclose(stochastic[0], stochastic[1])


def test_flow_renoise_matches_forward_marginal():
    f = FlowSchedule()
    g = torch.Generator().manual_seed(7)
    a, t_next, t = -0.4, 0.8, 0.5
    n = 200_000
    x_next = f.interpolate(torch.full((n,), a), torch.randn(n, generator=g), t_next)
    x_t = f.renoise(x_next, t_next, t, generator=g)
    assert x_t.mean().item() == pytest.approx(t * a, abs=5e-3)
    assert x_t.std().item() == pytest.approx(1 - t, abs=5e-3)


@pytest.mark.parametrize("sched", [DiffusionSchedule(100), FlowSchedule()])
def test_both_schedules_answer_the_same_questions(sched):
    """The uniform interface the steering sampler drives (``Schedule``): no kind branches."""
    from vls.policies.schedulers import Schedule

    assert isinstance(sched, Schedule)
    grid = sched.grid(5)
    assert len(grid) == 5 and all(a != b for a, b in grid)
    assert all(grid[i][1] == grid[i + 1][0] for i in range(4))  # consecutive pairs
    g = torch.Generator().manual_seed(3)
    x, out = torch.randn(2, 4, 3, generator=g), torch.randn(2, 4, 3, generator=g)
    time, nxt = grid[2]
    assert torch.equal(sched.predict_clean(x, out, time),
                       sched.predict_x0(x, out, time) if sched.prediction_type == "epsilon"
                       else sched.predict_x1(x, out, time))
    x_next, clean = sched.step(x, out, time, nxt, noise=0.0)
    assert torch.equal(clean, sched.predict_clean(x, out, time))
    back = sched.renoise(x_next, nxt, time, generator=g)
    assert back.shape == x.shape


def test_time_directions_and_prediction_types():
    d, f = DiffusionSchedule(100), FlowSchedule()
    assert d.prediction_type == "epsilon" and f.prediction_type == "velocity"
    assert d.grid(4)[0][0] == 100 and d.grid(4)[-1][1] == 0          # k = K .. 0, decreasing
    assert all(a > b for a, b in d.grid(4))
    assert f.grid(4)[0][0] == 0.0 and f.grid(4)[-1][1] == 1.0        # t = 0 .. 1, increasing
    assert all(a < b for a, b in f.grid(4))
    assert (d.default_mcmc_steps, f.default_mcmc_steps) == (4, 1)


def test_guidance_scale_is_eq2_for_epsilon_and_eq3_for_velocity():
    d = DiffusionSchedule(100)
    for k in (1, 50, 100):
        assert d.guidance_scale(k) == -math.sqrt(1 - d.alpha_bar(k))
    assert FlowSchedule().guidance_scale(0.3) == 1.0
    # a gradient added with that scale moves the clean estimate *up* the reward in both cases
    g = torch.ones(1, 2, 2)
    x, out = torch.zeros(1, 2, 2), torch.zeros(1, 2, 2)
    for sched, time in ((d, 50), (FlowSchedule(), 0.5)):
        moved = sched.predict_clean(x, out + sched.guidance_scale(time) * g, time)
        assert (moved - sched.predict_clean(x, out, time) > 0).all()


def test_flow_step_clip_bounds_the_clean_estimate():
    f = FlowSchedule()
    x = torch.zeros(1, 3, 2)
    v = torch.full((1, 3, 2), 4.0)
    x_next, x1 = f.step(x, v, 0.5, 0.75, clip=1.0)
    assert x1.abs().max() <= 1.0
    unclipped, _ = f.step(x, v, 0.5, 0.75)
    assert torch.equal(f.step(x, v, 0.5, 0.75, clip=None)[0], unclipped)
    assert x_next.max() < unclipped.max()

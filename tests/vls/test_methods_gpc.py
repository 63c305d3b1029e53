"""GPC (vls.methods.gpc): the composed score of two Gaussian policies is the analytic score of
their geometric mixture; a flow partner read as ε matches the diffusion ε of the same data; the
test-time weight search; the composed policy under the one steering sampler."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
import torch

from vls.methods.gpc import ComposedPolicy, flow_as_epsilon, search_weight
from vls.policies.schedulers import DiffusionSchedule, FlowSchedule

T, D = 4, 2


class _Norm(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.action_low, self.action_high = -torch.ones(D), torch.ones(D)


class Gaussian:
    """A frozen 'policy' whose data is N(m, s² I) per element: the optimal ε / v in closed form."""

    def __init__(self, kind: str, m: float, s: float):
        self.kind, self.m, self.s = kind, m, s
        self.horizon, self.action_dim, self.n_action_steps = T, D, 2
        self.schedule = DiffusionSchedule(100) if kind == "diffusion" else FlowSchedule()
        self.normalizer = _Norm()
        self.cfg = SimpleNamespace(encoding_dim=1)
        self.device = torch.device("cpu")

    def encode(self, obs):
        return torch.zeros(1, 1)

    def unnormalize(self, x):
        return x

    def log_density_grad(self, x, ab):
        """∇_x log p_k(x) at diffusion level ᾱ: x ~ N(√ᾱ m, ᾱ s² + 1 - ᾱ)."""
        return -(x - math.sqrt(ab) * self.m) / (ab * self.s**2 + 1 - ab)

    def model_output(self, x, time, cond):
        if self.kind == "diffusion":
            ab = self.schedule.alpha_bar(int(time))
            return -math.sqrt(1 - ab) * self.log_density_grad(x, ab)
        t = float(time)
        var = t**2 * self.s**2 + (1 - t) ** 2
        a_hat = self.m + t * self.s**2 * (x - t * self.m) / var
        eps_hat = (x - t * a_hat) / (1 - t)
        return a_hat - eps_hat


@pytest.mark.parametrize("w", [0.0, 0.3, 0.5, 1.0])
@pytest.mark.parametrize("k", [1, 40, 100])
def test_composed_score_is_the_geometric_mixtures_analytic_score(w, k):
    p1, p2 = Gaussian("diffusion", -0.5, 0.2), Gaussian("diffusion", 0.7, 0.4)
    comp = ComposedPolicy(p1, p2, w)
    x = torch.linspace(-2, 2, T * D).view(1, T, D)
    ab = p1.schedule.alpha_bar(k)
    # score of p1^w p2^(1-w) at level k, through ε = -sqrt(1 - ᾱ) ∇ log p
    expected = -math.sqrt(1 - ab) * (w * p1.log_density_grad(x, ab) + (1 - w) * p2.log_density_grad(x, ab))
    got = comp.model_output(x, k, comp.encode(None))
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("k", [1, 10, 50, 99])
def test_flow_partner_read_as_epsilon_equals_the_diffusion_epsilon_of_the_same_data(k):
    diff, flow = Gaussian("diffusion", 0.3, 0.5), Gaussian("flow", 0.3, 0.5)
    x = torch.linspace(-1.5, 1.5, T * D).view(1, T, D)
    ab = diff.schedule.alpha_bar(k)
    torch.testing.assert_close(flow_as_epsilon(flow, x, ab, None), diff.model_output(x, k, None),
                               rtol=1e-4, atol=1e-5)
    # and so composing a diffusion policy with a flow policy of the same data changes nothing
    comp = ComposedPolicy(diff, flow, 0.4)
    torch.testing.assert_close(comp.model_output(x, k, comp.encode(None)), diff.model_output(x, k, None),
                               rtol=1e-4, atol=1e-5)


def test_composition_refuses_what_it_cannot_combine():
    with pytest.raises(ValueError, match="parametrization"):
        ComposedPolicy(Gaussian("flow", 0, 1), Gaussian("diffusion", 0, 1), 0.5)
    other = Gaussian("diffusion", 0, 1)
    other.normalizer.action_high = 2 * torch.ones(D)
    with pytest.raises(ValueError, match="normalize"):
        ComposedPolicy(Gaussian("diffusion", 0, 1), other, 0.5)


def test_weight_search_takes_the_best_weight_of_the_grid():
    grid = [round(0.1 * i, 1) for i in range(11)]
    best, scores = search_weight(lambda w: -(w - 0.7) ** 2, grid)
    assert best == 0.7 and list(scores) == grid


def test_composed_policy_runs_under_the_steering_sampler_and_weight_one_is_the_run_policy():
    from vls.steering import SteeringConfig, steer

    p1, p2 = Gaussian("diffusion", -0.5, 0.2), Gaussian("diffusion", 0.7, 0.4)
    cfg = SteeringConfig(batch_size=1, num_steps=5, guidance=False, fk=False, rbf=False, mcmc_steps=1, eta=0.0)
    alone = steer(p1, torch.zeros(1, 1), None, None, cfg, generator=torch.Generator().manual_seed(0))
    comp = ComposedPolicy(p1, p2, 1.0)
    same = steer(comp, comp.encode(None), None, None, cfg, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(same.chunk, alone.chunk)
    mixed = ComposedPolicy(p1, p2, 0.5)
    out = steer(mixed, mixed.encode(None), None, None, cfg, generator=torch.Generator().manual_seed(0))
    # the product of N(-0.5, 0.2²)^½ N(0.7, 0.4²)^½ has mean (-0.5/0.04 + 0.7/0.16)/(1/0.04 + 1/0.16) = -0.26
    assert abs(float(out.chunk.mean()) - (-0.26)) < 0.25


def test_reward_scored_weight_search_runs_without_a_success_signal(tmp_path):
    """--score reward: each weight is scored by the instruction's stage-1 reward of its first
    chunks on the tuning scene (negative squared distances in m^2), and the best one is named."""
    import json

    from vls.evaluation.gpc_search import main

    assert main(["--task", "touch_cube", "--method", "gpc", "--score", "reward", "--grid", "0,1",
                 "--episodes", "1", "--chunks", "1", "--seed", "500", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "search.json").read_text())
    scores = {float(w): s for w, s in doc["scores"].items()}
    assert set(scores) == {0.0, 1.0} and all(-1.0 < s < 0.0 for s in scores.values())
    assert doc["best"] == max(scores, key=scores.get) and doc["score"] == "reward"

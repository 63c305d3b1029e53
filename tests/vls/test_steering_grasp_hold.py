"""Grasp hold: the reward on the gripper channel, steering on a toy whose gripper is bimodal,
and the controller state that switches it on."""

import pytest
import torch

from vls.agent import grasp_hold_for
from vls.controller import ControllerConfig, StageController, as_decision
from vls.steering import SteeringConfig, steer
from vls.steering.grasp_hold import grasp_hold_reward
from vls.steering.toy import GaussianMixturePolicy, PlanarTrajectory

# chunks (T = 1, D = 2): [x, gripper]; 80% of the prior opens the gripper (1), 20% keeps it closed
MEANS, STDS, WEIGHTS = [[0.3, 1.0], [0.3, 0.0]], [0.1, 0.1], [0.8, 0.2]


def flat_reward(traj):
    """A stage reward that does not care where the chunk goes (B,)."""
    return torch.zeros(traj.shape[0], dtype=traj.dtype)


def closed_share(kind, weight, lam, chunks=10):
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS, kind=kind)
    hold = grasp_hold_reward(weight) if weight > 0 else None
    grippers = [steer(pol, pol.encode(), flat_reward, PlanarTrajectory(), SteeringConfig(batch_size=20, score_on="x0_direct", lambda_max=lam),
                      guidance_weight=1.0 if lam > 0 else 0.0, generator=torch.Generator().manual_seed(s), action_reward=hold).particles[:, 0, 1]
                for s in range(chunks)]
    return (torch.cat(grippers) < 0.5).float().mean().item()


def test_hold_reward_is_minus_weight_times_the_mean_positive_opening():
    a = torch.zeros(3, 4, 8, requires_grad=True)
    with torch.no_grad():
        a[1, :, -1] = 1.0
        a[2, :2, -1] = 2.0  # commands past "open" cost more (and keep their gradient)
        a[2, 2:, -1] = -1.0  # commands past "closed" cost nothing
    r = grasp_hold_reward(0.05)(a)
    assert torch.allclose(r, torch.tensor([0.0, -0.05, -0.05]))
    (grad,) = torch.autograd.grad(r.sum(), a)
    assert torch.allclose(grad[2, :, -1], torch.tensor([-0.0125, -0.0125, 0.0, 0.0]))
    assert torch.count_nonzero(grad[..., :-1]) == 0  # the joints are left to the stage reward
    with pytest.raises(ValueError, match=">= 0"):
        grasp_hold_reward(-1.0)


def test_open_goal_mirrors_the_hold_reward():
    a = torch.zeros(3, 4, 8, requires_grad=True)
    with torch.no_grad():
        a[1, :, -1] = 1.0        # open: costs nothing
        a[2, :2, -1] = -1.0      # past "closed": costs more, keeps its gradient
        a[2, 2:, -1] = 2.0       # past "open": nothing
    r = grasp_hold_reward(0.05, "open")(a)
    assert torch.allclose(r, torch.tensor([-0.05, 0.0, -0.05]))
    (grad,) = torch.autograd.grad(r.sum(), a)
    assert torch.allclose(grad[2, :, -1], torch.tensor([0.0125, 0.0125, 0.0, 0.0]))
    with pytest.raises(ValueError, match="'closed' or 'open'"):
        grasp_hold_reward(0.05, "ajar")


def open_share(kind, lam, chunks=10):
    """Share of open-gripper particles on the toy whose prior opens it 80% of the time, with the
    modes swapped so that 80% keep it closed."""
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS[::-1], kind=kind)
    grippers = [steer(pol, pol.encode(), flat_reward, PlanarTrajectory(), SteeringConfig(batch_size=20, score_on="x0_direct", lambda_max=lam),
                      guidance_weight=1.0 if lam > 0 else 0.0, generator=torch.Generator().manual_seed(s),
                      action_reward=grasp_hold_reward(3.0, "open") if lam > 0 else None).particles[:, 0, 1]
                for s in range(chunks)]
    return (torch.cat(grippers) > 0.5).float().mean().item()


@pytest.mark.parametrize("kind,lam", [("diffusion", 10.0), ("flow", 3.0)])
def test_open_goal_steers_a_mostly_closed_gripper_open(kind, lam):
    assert open_share(kind, 0.0) < 0.5
    assert open_share(kind, lam) >= 0.95


def test_runner_asks_to_open_after_a_retry_and_to_hold_while_carrying():
    ctrl = StageController(ControllerConfig(), num_stages=2,
                           stage_query=lambda q: as_decision({"action": "maintain"} if not q.gripper_closed
                           else {"action": "reinforce" if q.gripper_opening < 0.25 else "advance"},
                           q.current_stage))
    cfg = SteeringConfig(grasp_hold=0.05)
    ctrl.observe(-1.0, gripper=1.0)
    ctrl.observe(-1.0, gripper=0.02)  # missed: the answer retries
    assert grasp_hold_for(cfg, ctrl) == (0.05, "open")
    assert grasp_hold_for(SteeringConfig(), ctrl)[0] == 0.0  # vls-no-hold: no gripper reward at all
    ctrl.observe(-1.0, gripper=0.9)
    assert grasp_hold_for(cfg, ctrl)[0] == 0.0
    ctrl.observe(-1.0, gripper=0.48)  # closed on the cube: advance and hold
    assert ctrl.stage == 2 and grasp_hold_for(cfg, ctrl) == (0.05, "closed")


@pytest.mark.parametrize("kind,lam", [("diffusion", 10.0), ("flow", 3.0)])
def test_hold_steers_the_gripper_channel_closed(kind, lam):
    assert closed_share(kind, 0.0, lam) < 0.5  # the closed mode holds 20% of the prior
    assert closed_share(kind, 3.0, lam) >= 0.95


def test_the_controller_reads_the_stage_reward_without_the_hold_term():
    """Selection and FK score the hold term; ``res.reward`` (what Eq. 8/9 and ``keep_closed``
    read) is the stage program's alone, so the hold cannot keep the progress down by itself."""
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS)

    def stage(traj):  # (B,): the chunk's x against 0.3
        return -(traj[:, :, 0] - 0.3).pow(2).mean(-1)

    hold = grasp_hold_reward(3.0)
    res = steer(pol, pol.encode(), stage, PlanarTrajectory(), SteeringConfig(batch_size=8, score_on="x0_direct", lambda_max=1.0),
                generator=torch.Generator().manual_seed(0), action_reward=hold)
    assert torch.allclose(res.stage_rewards, stage(PlanarTrajectory()(res.particles)))
    assert torch.allclose(res.rewards, res.stage_rewards + hold(res.particles))
    assert res.reward == pytest.approx(float(res.stage_rewards[res.best_index]))
    assert res.best_index == int(res.rewards.argmax())  # selection keeps the hold term
    assert (res.rewards < res.stage_rewards).any()  # some particle opens: the two differ


def test_steer_refuses_an_action_reward_without_a_stage_reward():
    pol = GaussianMixturePolicy(MEANS, STDS, WEIGHTS)
    cfg = SteeringConfig(batch_size=1, guidance=False, fk=False, rbf=False, mcmc_steps=1)
    with pytest.raises(ValueError, match="action_reward"):
        steer(pol, pol.encode(), None, None, cfg, generator=torch.Generator(),
              action_reward=grasp_hold_reward(1.0))


def test_controller_keeps_closed_only_while_holding_before_the_goal():
    ctrl = StageController(ControllerConfig(r_high=0.95, r_low=0.85), num_stages=2)
    cfg = SteeringConfig(grasp_hold=0.05)
    assert not ctrl.keep_closed and grasp_hold_for(cfg, ctrl)[0] == 0.0  # nothing observed yet
    ctrl.observe(-1.0, gripper=1.0)  # open: nothing to hold
    assert not ctrl.keep_closed
    ctrl.observe(-1.0, gripper=0.02)  # "gripper closed" on nothing (Eq. 9 advances to stage 2)
    assert ctrl.stage == 2 and not ctrl.keep_closed
    ctrl.observe(-1.0, gripper=0.48)  # now around a cube (re-baselined: progress 0)
    assert ctrl.keep_closed and grasp_hold_for(cfg, ctrl) == (0.05, "closed")
    assert grasp_hold_for(SteeringConfig(), ctrl)[0] == 0.0  # the paper presets: off
    ctrl.observe(-0.5, gripper=0.48)  # progress 0.5: still on the way
    assert ctrl.keep_closed
    ctrl.observe(-0.15, gripper=0.48)  # progress 0.85 >= release_progress, below r_high: may let go
    assert ctrl.stage == 2 and not ctrl.keep_closed
    ctrl.observe(-0.5, gripper=0.48)  # drifted away again: hold
    assert ctrl.keep_closed
    decision = ctrl.observe(-0.01, gripper=0.48)  # progress 0.99 > r_high: Eq. 9 advances past the last stage
    assert decision.action == "advance" and ctrl.done and not ctrl.keep_closed
    assert grasp_hold_for(cfg, None)[0] == 0.0


def test_hold_thresholds_are_checked():
    with pytest.raises(ValueError, match="held_opening"):
        ControllerConfig(held_opening=0.7)
    with pytest.raises(ValueError, match="release_progress"):
        ControllerConfig(release_progress=1.5)


def test_hold_reward_reads_the_action_spaces_gripper_commands():
    """LIBERO: channel 6 of 7, -1 open / 1 closed; the same costs as the tabletop's 1 / 0."""
    a = torch.zeros(3, 4, 7)
    a[0, :, 6] = 1.0          # closed: holding costs nothing
    a[1, :, 6] = -1.0         # open
    a[2, :, 6] = 0.0          # half open
    hold = grasp_hold_reward(0.05, index=6, open_cmd=-1.0, closed_cmd=1.0)(a)
    assert torch.allclose(hold, torch.tensor([0.0, -0.05, -0.025]))
    reopen = grasp_hold_reward(0.05, "open", index=6, open_cmd=-1.0, closed_cmd=1.0)(a)
    assert torch.allclose(reopen, torch.tensor([-0.05, 0.0, -0.025]))
    with pytest.raises(ValueError, match="distinct"):
        grasp_hold_reward(0.05, open_cmd=1.0, closed_cmd=1.0)

"""Adaptive guidance weight (Eq. 8), Schmitt-trigger stage switching (Eq. 9), VLM query budget, stage trace."""

import math

import pytest
import torch

from vls.controller import (
    ControllerConfig,
    StageController,
    adaptive_weight,
    as_decision,
    normalized_progress,
)

BASE = -0.2  # reward of a stage's first chunk (negative, 0 at the goal)


def reward_at(progress: float) -> float:
    """The stage reward whose normalized progress is ``progress`` (R = R_base · (1 - ρ))."""
    return BASE * (1.0 - progress)


class Recorder:
    def __init__(self, answer=None):
        self.queries = []
        self.answer = answer or {"action": "maintain", "guidance_on": True}

    def __call__(self, query):
        self.queries.append(query)
        return self.answer(query) if callable(self.answer) else self.answer


def test_normalized_progress():
    assert normalized_progress(-0.2, -0.2) == 0.0
    assert normalized_progress(-0.05, -0.2) == pytest.approx(0.75)
    assert normalized_progress(0.0, -0.2) == 1.0
    assert normalized_progress(-0.5, -0.2) == 0.0   # worse than the start: clipped
    assert normalized_progress(0.3, -0.2) == 1.0    # positive reward: clipped
    assert normalized_progress(-0.1, 0.0) == 1.0    # stage began already satisfied


def test_adaptive_weight_is_monotone_unitless_and_matches_the_formula():
    rhos = torch.linspace(0, 1, 101).tolist()
    ws = [adaptive_weight(r, 25.0, 0.8) for r in rhos]
    assert all(a > b for a, b in zip(ws, ws[1:], strict=False))  # strictly decreasing
    assert all(0.0 < w <= 1.0 for w in ws)
    assert ws[0] == pytest.approx(1.0, rel=1e-6)                  # far from the goal: full λ_max
    assert adaptive_weight(0.8, 25.0, 0.8) == pytest.approx(0.5)
    assert ws[-1] == pytest.approx(1.0 / (1 + math.exp(5.0)))      # near completion: ~0.007
    assert adaptive_weight(0.0, 25.0, 100.0) == pytest.approx(1.0)  # no overflow
    assert adaptive_weight(100.0, 25.0, 0.0) >= 0.0


def test_controller_lambda_follows_progress_and_fixed_mode_ignores_it():
    ctrl = StageController(ControllerConfig(), num_stages=1)
    assert ctrl.guidance_weight == pytest.approx(1.0, rel=1e-6)
    seen = []
    for rho in (0.0, 0.3, 0.5, 0.7):
        ctrl.observe(reward_at(rho))
        seen.append(ctrl.guidance_weight)
    assert all(a > b for a, b in zip(seen, seen[1:], strict=False))
    assert seen[-1] == adaptive_weight(0.7, 25.0, 0.8)
    # each trace row holds the weight its chunk ran with (before the observation)
    assert [row["guidance_weight"] for row in ctrl.trace] == [adaptive_weight(0.0, 25.0, 0.8),
                                                             *seen[:-1]]
    fixed = StageController(ControllerConfig(adaptive=False), num_stages=1)
    fixed.observe(reward_at(0.7))
    assert fixed.guidance_weight == 1.0


def noisy_progress(n=40, seed=0):
    """Progress hovering around 0.7 with ±0.09 noise: crosses 0.7 often, never 0.6/0.8 cleanly."""
    g = torch.Generator().manual_seed(seed)
    return (0.7 + 0.09 * (2 * torch.rand(n, generator=g) - 1)).tolist()


def test_schmitt_trigger_does_not_chatter_where_a_single_threshold_does():
    seq = noisy_progress()
    schmitt = StageController(ControllerConfig(), num_stages=2,
                              stage_query=Recorder())
    single = StageController(ControllerConfig(switching="single", single_threshold=0.7),
                             num_stages=2, stage_query=Recorder())
    schmitt.observe(BASE)  # first chunk sets R_base
    single.observe(BASE)
    for rho in seq:
        schmitt.observe(reward_at(rho))
        single.observe(reward_at(rho))
    flips = sum(1 for row in single.trace if row["triggers"])
    assert flips >= 8                                         # the single threshold chatters
    assert sum(1 for row in schmitt.trace if row["triggers"]) == 0
    assert single.queries_used == 10                          # capped at the episode budget


def test_schmitt_trigger_fires_once_up_and_once_down_with_hysteresis():
    rec = Recorder()
    ctrl = StageController(ControllerConfig(), num_stages=1, stage_query=rec)
    for rho in [0.0, 0.5, 0.79, 0.85, 0.75, 0.9, 0.65, 0.61, 0.55, 0.7, 0.62, 0.81]:
        ctrl.observe(reward_at(rho))
    assert [q.trigger for q in rec.queries] == ["reward_high", "reward_low", "reward_high"]
    assert rec.queries[0].reason == "reward rose above 80%"
    assert rec.queries[1].reason == "reward dropped below 60%"
    assert rec.queries[0].normalized_reward == pytest.approx(0.85)


def test_advance_on_high_reward_rebases_the_next_stage():
    rec = Recorder({"action": "advance", "guidance_on": True})
    ctrl = StageController(ControllerConfig(), num_stages=2, stage_query=rec)
    ctrl.observe(BASE)
    ctrl.observe(reward_at(0.9))
    assert ctrl.stage == 2 and ctrl.progress is None
    assert ctrl.guidance_weight == pytest.approx(1.0, rel=1e-6)          # new stage: full strength again
    ctrl.observe(-0.4)                                        # stage-2 base
    ctrl.observe(-0.04)                                       # ρ = 0.9 -> advance past the last
    assert ctrl.done and ctrl.stage == 0 and ctrl.guidance_weight == 0.0 and not ctrl.guidance_on
    assert [row["next_stage"] for row in ctrl.trace] == [1, 2, 2, 0]


def test_gripper_events_trigger_and_guidance_off_gives_zero_weight():
    rec = Recorder(lambda q: {"action": "advance", "guidance_on": False}
                   if q.reason == "gripper closed" else {"action": "maintain", "guidance_on": True})
    ctrl = StageController(ControllerConfig(), num_stages=2, stage_query=rec)
    ctrl.observe(BASE, gripper=1.0)          # open at the start: no event
    ctrl.observe(reward_at(0.2), gripper=0.9)
    assert not rec.queries
    ctrl.observe(reward_at(0.3), gripper=0.1)  # closed
    assert rec.queries[-1].trigger == "gripper" and rec.queries[-1].gripper_closed
    assert rec.queries[-1].gripper_opening == pytest.approx(0.1)  # the measured value, for the VLM
    assert ctrl.stage == 2 and ctrl.guidance_weight == 0.0
    ctrl.observe(-0.3, gripper=1.0)            # opened: maintain, guidance back on
    assert rec.queries[-1].reason == "gripper opened" and ctrl.stage == 2 and ctrl.guidance_weight > 0


def test_fingers_that_come_together_on_a_held_object_trigger_object_lost():
    rec = Recorder(lambda q: {"action": "reinforce", "stage": 1} if q.trigger == "object_lost"
                   else {"action": "advance"} if q.reason == "gripper closed" else {"action": "maintain"})
    ctrl = StageController(ControllerConfig(), num_stages=2, stage_query=rec)
    ctrl.observe(BASE, gripper=1.0)
    ctrl.observe(reward_at(0.5), gripper=0.48)    # closed around the cube: advance to stage 2
    ctrl.observe(BASE, gripper=0.45)              # still held: the fingers settle, no event
    assert [q.trigger for q in rec.queries] == ["gripper"] and ctrl.stage == 2
    assert not ctrl.reopen
    ctrl.observe(reward_at(0.3), gripper=0.01)    # the cube slipped out
    lost = rec.queries[-1]
    assert lost.trigger == "object_lost" and lost.gripper_closed and lost.current_stage == 2
    assert ctrl.stage == 1 and ctrl.reopen and not ctrl.keep_closed
    ctrl.observe(BASE, gripper=0.01)              # still shut: keep asking to open, no new event
    assert len(rec.queries) == 2 and ctrl.reopen
    ctrl.observe(BASE, gripper=0.9)               # opened: "gripper opened", reopen is over
    assert rec.queries[-1].reason == "gripper opened" and ctrl.stage == 1 and not ctrl.reopen
    ctrl.observe(BASE, gripper=0.02)              # shut on nothing again: the answer (advance) decides
    assert rec.queries[-1].trigger == "gripper" and ctrl.stage == 2 and not ctrl.reopen


def test_reopen_follows_a_retry_decision_on_a_missed_grasp_only():
    def answer(action):
        ctrl = StageController(ControllerConfig(), num_stages=2,
                               stage_query=Recorder({"action": action}))
        ctrl.observe(BASE, gripper=1.0)
        ctrl.observe(reward_at(0.5), gripper=0.02)  # closed on nothing
        return ctrl

    assert answer("reinforce").reopen and answer("reinforce").stage == 1
    assert not answer("maintain").reopen
    empty_touch = StageController(ControllerConfig(), num_stages=1,
                                  stage_query=Recorder({"action": "reinforce"}))
    empty_touch.observe(BASE, gripper=0.02)        # closed from the start: no gripper event
    empty_touch.observe(reward_at(0.9))            # a reward trigger answered reinforce
    assert empty_touch.queries_used == 1 and empty_touch.trace[-1]["decision"]["action"] == "reinforce"
    assert not empty_touch.reopen                  # not a grasp retry: the fingers stay as they are


def test_eq9_sends_a_lost_object_back_to_the_stage_before():
    ctrl = StageController(ControllerConfig(), num_stages=3)
    ctrl.observe(BASE, gripper=1.0)
    ctrl.observe(reward_at(0.2), gripper=0.48)   # gripper closed -> Eq. 9 advances
    ctrl.observe(BASE, gripper=0.48)              # stage 2's base
    ctrl.observe(reward_at(0.95), gripper=0.48)  # reward high -> advances again
    assert ctrl.stage == 3
    ctrl.observe(BASE, gripper=0.0)
    assert ctrl.trace[-1]["triggers"] == ["the closed gripper lost the object it held"]
    assert ctrl.stage == 2 and ctrl.reopen and ctrl.trace[-1]["decided_by"] == "fallback"


def test_reinforce_rebases_and_restores_strong_guidance():
    rec = Recorder({"action": "reinforce", "guidance_on": True})
    ctrl = StageController(ControllerConfig(), num_stages=1, stage_query=rec)
    for rho in (0.0, 0.9, 0.5):  # up (reinforce → rebased), then the new base
        ctrl.observe(reward_at(rho))
    assert ctrl.stage == 1 and ctrl.guidance_weight == adaptive_weight(0.0, 25.0, 0.8)


def test_reinforce_after_a_reward_drop_keeps_the_stage_baseline():
    """A drop answered *reinforce* on the same stage measures progress against the stage's start
    as before; re-baselining on a chunk already near the goal would make ρ noise."""
    answers = {"reward_high": {"action": "maintain", "guidance_on": False},
               "reward_low": {"action": "reinforce", "guidance_on": True}}
    ctrl = StageController(ControllerConfig(), num_stages=1,
                           stage_query=Recorder(lambda q: answers[q.trigger]))
    for rho in (0.0, 0.97, 0.0):  # near the goal (guidance off), then the drop
        ctrl.observe(reward_at(rho))
    assert ctrl.guidance_on and ctrl.guidance_weight == adaptive_weight(0.0, 25.0, 0.8)
    ctrl.observe(reward_at(0.7))  # steered back: 70% of the way from the stage's start
    assert ctrl.progress == pytest.approx(0.7)
    assert [t["decision"]["action"] for t in ctrl.trace if t["decision"]] == ["maintain", "reinforce"]


def test_budget_spent_or_failing_vlm_falls_back_to_eq9():
    def broken(query):
        raise TimeoutError("VLM did not answer")

    ctrl = StageController(ControllerConfig(), num_stages=2, stage_query=broken)
    ctrl.observe(BASE)
    ctrl.observe(reward_at(0.95))
    assert ctrl.stage == 2 and ctrl.trace[-1]["decided_by"] == "fallback"
    assert ctrl.queries_used == 1
    none = StageController(ControllerConfig(max_vlm_queries=0), num_stages=1,
                           stage_query=Recorder())
    none.observe(BASE, gripper=1.0)
    none.observe(reward_at(0.1), gripper=0.0)   # gripper closed -> Eq. 9 advances
    assert none.done and none.queries_used == 0
    keep = StageController(ControllerConfig(fallback="maintain"), num_stages=1)
    keep.observe(BASE)
    keep.observe(reward_at(0.95))
    assert keep.stage == 1


def test_nan_reward_is_ignored_and_trace_is_json_ready():
    import json

    ctrl = StageController(ControllerConfig(), num_stages=1)
    ctrl.observe(float("nan"))
    ctrl.observe(None)
    ctrl.observe(BASE)
    assert ctrl.progress == 0.0 and len(ctrl.trace) == 3
    json.dumps(ctrl.trace)


def test_decisions_from_rewards_vlm_or_dicts():
    from rewards.vlm.schema import StageDecision as VLMDecision

    d = as_decision(VLMDecision(action="advance", stage=2, guidance_on=False, evidence="grasped"))
    assert (d.action, d.stage, d.guidance_on, d.evidence) == ("advance", 2, False, "grasped")
    assert as_decision({"action": "maintain"}).guidance_on
    assert as_decision({"action": "advance"}, 2).stage == 3          # the stage the action implies
    assert as_decision({"action": "reinforce"}, 2).stage == 2
    assert as_decision(d) is d                                       # one StageDecision type
    with pytest.raises(ValueError, match="action"):
        as_decision({"guidance_on": True})
    with pytest.raises(ValueError):
        ControllerConfig(r_low=0.9, r_high=0.8)


def test_release_open_lets_a_held_object_go_on_the_last_stage_near_its_goal():
    from vls.agent import grasp_hold_for
    from vls.steering import SteeringConfig

    steering = SteeringConfig(grasp_hold=0.05)
    cfg = ControllerConfig(release_open=0.9, held_opening=0.0, gripper_trigger=False,
                           r_high=0.99, r_low=0.01)
    c = StageController(cfg, num_stages=2)
    c.observe(-0.1, gripper=0.02)              # stage 1, closed on a rim: held
    assert not c.release and grasp_hold_for(steering, c) == (0.05, "closed")
    c._switch(2)
    c.observe(-0.1, gripper=0.02)              # the place stage starts: progress 0
    assert c.keep_closed and not c.release
    c.observe(-0.005, gripper=0.02)            # 95% of the way: let go
    assert c.release and grasp_hold_for(steering, c) == (0.05, "open")
    off = StageController(ControllerConfig(held_opening=0.0, gripper_trigger=False), num_stages=1)
    off.observe(-0.1, gripper=0.02)
    off.observe(-0.005, gripper=0.02)
    assert not off.release                     # default: the policy releases when it will


def test_done_within_m_decides_completion_by_distance():
    """A long carry: at 98% relative progress the chunk is still √0.01 = 10 cm off (R_base -0.5
    m²), so with a 2 cm gate ρ stays at r_high -- no reward_high, λ half strength, the bowl held
    -- until √(-R) ≤ 2 cm, where the stage completes (ρ = 1) and the release opens; judged by
    where the arm is (``reward_here``) when given."""
    from vls.controller import within

    assert within(-0.0004, 0.02) and not within(-0.00041, 0.02) and within(-1.0, None)
    cfg = ControllerConfig(done_within_m=0.02, release_open=0.9, held_opening=0.0,
                           gripper_trigger=False, r_high=0.95, r_low=0.85, offset=0.95)
    c = StageController(cfg, num_stages=1, stage_query=Recorder())
    c.observe(-0.5, gripper=0.02)
    assert c.progress == 0.0 and c.keep_closed
    decision = c.observe(-0.01, gripper=0.02)      # ρ = 0.98 by the relative measure
    assert decision is None and c.progress == 0.95 and c.trace[-1]["near_goal"] is False
    assert c.guidance_weight == pytest.approx(0.5)
    assert c.keep_closed and not c.release
    decision = c.observe(-0.0003, gripper=0.02)    # 1.7 cm: within the gate, done
    assert c.progress == 1.0 and decision is not None and decision.action == "maintain"   # the recorder's answer
    assert c.trace[-1]["triggers"] == ["reward rose above 95%"] and c.trace[-1]["near_goal"]
    assert c.release and not c.keep_closed
    moving = StageController(cfg, num_stages=1, stage_query=Recorder())  # the chunk plans the goal ...
    moving.observe(-0.5, gripper=0.02)
    moving.observe(-0.0001, gripper=0.02, reward_here=-0.0064)   # ... the arm is 8 cm from it
    assert moving.progress == 0.95 and moving.keep_closed and not moving.release
    moving.observe(-0.0001, gripper=0.02, reward_here=-0.0001)   # 1 cm: near, by where it is
    assert moving.release and moving.trace[-1]["near_goal"]
    started_near = StageController(cfg, num_stages=1)  # its first chunk already planned the goal
    started_near.observe(-0.001, reward_here=-0.0225)       # the arm 15 cm away: ρ 0, not 1
    assert started_near.progress == 0.0
    assert started_near.observe(-0.0008, reward_here=-0.0001).action == "advance"  # done by distance
    ungated = StageController(ControllerConfig(r_high=0.95, r_low=0.85), num_stages=1)
    ungated.observe(-0.5)
    assert ungated.observe(-0.01).action == "advance"           # the paper's ρ: done at 10 cm
    with pytest.raises(ValueError, match="done_within_m"):
        ControllerConfig(done_within_m=0.0)


def test_open_until_m_keeps_an_empty_gripper_open_until_the_arm_is_at_the_grasp():
    """Traced on libero_goal_swap/1: the policy closed 6 cm above the bowl four times. With a
    3 cm ``open_until_m`` the grasp-hold reward asks for "open" while the arm (R_here) is
    farther; near the goal, or once the gripper holds something, it no longer does."""
    from vls.agent import grasp_hold_for
    from vls.steering import SteeringConfig

    steering = SteeringConfig(grasp_hold=0.05)
    c = StageController(ControllerConfig(open_until_m=0.03, held_opening=0.0), num_stages=2)
    assert not c.hold_open                                   # nothing seen yet
    c.observe(-0.01, gripper=1.0, reward_here=-0.0036)      # open, 6 cm from the grasp point
    assert c.hold_open and grasp_hold_for(steering, c) == (0.05, "open")
    c.observe(-0.001, gripper=1.0, reward_here=-0.0004)     # 2 cm: the policy may close
    assert not c.hold_open and grasp_hold_for(steering, c) == (0.0, "closed")
    c.observe(-0.001, gripper=1.0, reward_here=-0.0036)
    c.observe(-0.001, gripper=0.02, reward_here=-0.0036)    # closed: holding (held_opening 0)
    assert c.holding and not c.hold_open
    off = StageController(ControllerConfig(held_opening=0.0), num_stages=1)
    off.observe(-0.01, gripper=1.0, reward_here=-0.0036)
    assert not off.hold_open
    with pytest.raises(ValueError, match="open_until_m"):
        ControllerConfig(open_until_m=-0.01)


def test_held_object_is_the_nearest_centre_from_the_hand_within_reach():
    import numpy as np

    from vls.agent import HELD_RADIUS_M, Held

    ee = np.array([0.1, 0.2, 1.0])
    centres = {"bowl": np.array([0.1, 0.245, 0.99]), "plate": np.array([0.3, 0.2, 0.9])}
    held = Held.seen(centres, ee)
    assert held.label == "bowl"
    np.testing.assert_allclose(held.offset, [0.0, 0.045, -0.01])
    np.testing.assert_allclose(held.grasp_centre, centres["bowl"])
    far = {"plate": ee + np.array([HELD_RADIUS_M + 0.01, 0.0, 0.0])}
    for nothing in (Held.seen(far, ee), Held.seen({}, ee)):
        assert nothing.label is None and not nothing.offset.any()


def test_an_object_left_behind_rose_less_than_half_as_much_as_the_hand():
    import numpy as np

    from vls.agent import Held

    held = Held.seen({"bowl": np.array([0.0, 0.05, 0.90])}, np.array([0.0, 0.0, 0.95]))
    lifted = np.array([0.02, 0.0, 1.05])                          # the hand rose 10 cm
    assert not held.left_behind(np.array([0.02, 0.05, 0.99]), lifted)   # the bowl rose 9 cm
    assert held.left_behind(np.array([0.0, 0.05, 0.93]), lifted)        # 3 cm: tipped, not held
    assert held.left_behind(np.array([0.0, 0.05, 0.90]), lifted)        # never moved


def test_a_grasp_the_cameras_saw_miss_is_retried_even_when_fingers_cannot_tell():
    # held_opening 0 (a bowl's rim reads like nothing): only the cameras can say it missed
    cfg = ControllerConfig(held_opening=0.0, r_high=0.99, r_low=0.01)
    c = StageController(cfg, num_stages=2)
    c.observe(-0.1, gripper=1.0)
    c.observe(-0.05, gripper=0.02)                 # closed: Eq. 9 advances to the place stage
    assert c.stage == 2 and c.holding and not c.reopen
    d = c.observe(-0.05, gripper=0.02, missed=True)
    assert d is not None and d.action == "reinforce" and c.stage == 1
    assert c.trace[-1]["triggers"][0] == "the cameras saw the grasped object left behind"
    assert not c.holding and not c.keep_closed and c.reopen
    c.observe(-0.05, gripper=1.0)                  # the fingers opened: a new grasp
    assert not c.reopen and not c.holding
    c.observe(-0.01, gripper=0.02)
    assert c.holding                               # the next closure holds again


def test_the_lift_check_needs_the_held_object_tracked():
    with pytest.raises(ValueError, match="track_held"):
        ControllerConfig(lift_check_m=0.04)
    with pytest.raises(ValueError, match="> 0"):
        ControllerConfig(lift_check_m=0.0, track_held=True)
    assert ControllerConfig(lift_check_m=0.04, track_held=True).lift_check_m == 0.04


def test_missed_means_nothing_while_the_gripper_is_open():
    c = StageController(ControllerConfig(held_opening=0.0), num_stages=2)
    c.observe(-0.1, gripper=1.0)
    assert c.observe(-0.1, gripper=1.0, missed=True) is None and not c.reopen

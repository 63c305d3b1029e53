"""The agent looks again when a stage starts (``RunConfig.reperceive_on_stage``): the keypoints
of every object but the held one follow the objects' new centres (a drawer the last stage
opened carries its handle's keypoints along); off, the first look's keypoints stay. The libero
preset turns it on. No simulator: the looks are stand-ins, the controller is the real one."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from perception.pipeline import Keypoints
from sim.world import ActionSpace
from vls.agent import Look, SteeredAgent
from vls.controller import ControllerConfig, StageController
from vls.run_config import RunConfig, build_run_config

HANDLE, BOWL = "cabinet top drawer handle", "bowl"
FIRST = {HANDLE: np.array([0.05, -0.14, 1.09]), BOWL: np.array([-0.07, 0.01, 0.93])}
# what the second look sees: the drawer pulled open 15 cm, the bowl risen with the hand
LATER = {HANDLE: FIRST[HANDLE] + [0.0, 0.15, 0.0], BOWL: FIRST[BOWL] + [0.0, 0.0, 0.05]}


def keypoints(centres: dict[str, np.ndarray]) -> Keypoints:
    labels = [HANDLE, HANDLE, BOWL]
    xyz = np.array([centres[HANDLE] + [0.02, 0, 0], centres[HANDLE] - [0.02, 0, 0], centres[BOWL] + [0, 0, 0.02]])
    return Keypoints(xyz=xyz, labels=labels, pixels=np.zeros((3, 2), int), objects={}, masks={},
                     camera="front", centres={k: np.asarray(v, float) for k, v in centres.items()})


def agent(on: bool, monkeypatch) -> SteeredAgent:
    cfg = RunConfig(reperceive_on_stage=on, controller=ControllerConfig(track_held=True, held_opening=0.0))
    policy = SimpleNamespace(action_dim=7, n_action_steps=8, horizon=16)
    a = SteeredAgent(cfg, policy, None, ActionSpace(kind="ee_delta", dim=7, gripper_open=-1.0, gripper_closed=1.0))
    a.kp = keypoints(FIRST)
    a.centres = dict(a.kp.centres)
    a.kp_t = a.followed_keypoints()
    a.controller = StageController(a.ctrl_cfg, num_stages=2)
    a._look_again = lambda: Look({}, {})
    monkeypatch.setattr(a, "_perceive", lambda look: keypoints(LATER))
    return a


def chunk(reward: float):
    return SimpleNamespace(result=SimpleNamespace(reward=reward))


@pytest.mark.parametrize("on", [True, False])
def test_a_new_stage_moves_the_keypoints_of_what_is_not_held(on, monkeypatch):
    a = agent(on, monkeypatch)
    first = a.kp_t.numpy().copy()
    ee = FIRST[BOWL] + [0.0, 0.0, 0.03]                # the hand at the bowl
    assert a.observe(chunk(-0.1), gripper=1.0, ee=ee).look is None     # stage 1 goes on: no look
    out = a.observe(chunk(-0.05), gripper=0.02, ee=ee)  # closed: Eq. 9 advances to stage 2
    assert a.controller.stage == 2 and a.held.label == BOWL
    assert out.look is not None                         # one look: the held object's and the stage's
    moved = a.kp_t.numpy() - first
    if on:
        np.testing.assert_allclose(moved[:2], [[0.0, 0.15, 0.0]] * 2, atol=1e-6)  # the handle followed
    else:
        np.testing.assert_allclose(moved[:2], 0.0, atol=1e-6)
    np.testing.assert_allclose(moved[2], 0.0, atol=1e-6)  # the held bowl's keypoints stay either way


def test_the_libero_preset_turns_it_on_and_a_bad_run_section_is_refused(monkeypatch):
    assert not RunConfig().reperceive_on_stage                                   # tabletop: off
    assert build_run_config(overrides=["preset=libero"]).reperceive_on_stage
    assert not build_run_config(overrides=["preset=libero", "reperceive_on_stage=false"]).reperceive_on_stage
    import vls.steering.presets as presets

    monkeypatch.setattr(presets, "preset_run", lambda name: {"steering": {}, "no_such_option": 1})
    with pytest.raises(ValueError, match=r"run section sets \['no_such_option', 'steering'\]"):
        build_run_config(overrides=["preset=libero"])


def test_reward_here_scores_the_arm_staying_put_at_the_held_objects_centre(monkeypatch):
    """``done_within_m`` judges where the arm is: the stage's program scored on T copies of the
    hand, shifted to the held object's centre as the chunks are."""
    import torch

    a = agent(True, monkeypatch)
    goal = torch.tensor([0.1, 0.2, 0.9])
    seen = []

    def reward(stage, kp, traj):       # minus the mean squared distance of the path to the goal
        seen.append((stage, traj.shape))
        return -((traj - goal) ** 2).sum(-1).mean(-1)

    a.program = SimpleNamespace(reward=reward)
    decision = SimpleNamespace(score_stage=2, traj=np.zeros((16, 3)))
    ee = np.array([0.1, 0.2, 0.95])
    assert a._reward_here(decision, ee) == pytest.approx(-0.05 ** 2)
    assert seen == [(2, (1, 16, 3))]
    a.held = SimpleNamespace(offset=np.array([0.0, 0.0, -0.05]))   # the bowl's centre 5 cm below the hand
    assert a._reward_here(decision, ee) == pytest.approx(0.0, abs=1e-12)
    assert a._reward_here(SimpleNamespace(score_stage=0, traj=np.zeros((16, 3))), ee) is None
    assert a._reward_here(decision, None) is None

"""Method registry (ablations and baselines) and the Table 2 presets."""

import pytest

from vls.config import from_dict, to_dict
from vls.controller import ControllerConfig
from vls.policies.schedulers import DiffusionSchedule, FlowSchedule
from vls.steering import METHODS, SteeringConfig, load_preset, resolve_method

DESIGN_NAMES = {"base", "vls", "vls-no-grad", "vls-no-fk", "vls-no-rbf", "vls-no-mcmc",
                "vls-fixed-lambda", "vls-single-threshold", "vls-no-hold", "best-of-n", "itps"}


def test_every_design_method_is_registered_and_unknown_names_list_them():
    assert DESIGN_NAMES <= set(METHODS)
    with pytest.raises(ValueError, match="choose from"):
        resolve_method("vls-no-everything")


def test_each_ablation_removes_exactly_one_component():
    s, c = load_preset("calvin")
    full_s, full_c = resolve_method("vls", s, c)
    assert (full_s, full_c) == (s, c)
    changes = {
        "vls-no-grad": ({"guidance": False}, {}),
        "vls-no-fk": ({"fk": False}, {}),
        "vls-no-rbf": ({"rbf": False}, {}),
        "vls-no-mcmc": ({"mcmc_steps": 1}, {}),
        "vls-fixed-lambda": ({}, {"adaptive": False}),
        "vls-single-threshold": ({}, {"switching": "single"}),
    }
    for name, (ds, dc) in changes.items():
        ns, nc = resolve_method(name, s, c)
        diff_s = {k: v for k, v in to_dict(ns).items() if to_dict(s)[k] != v}
        diff_c = {k: v for k, v in to_dict(nc).items() if to_dict(c)[k] != v}
        assert (diff_s, diff_c) == (ds, dc), name


def test_guide_all_restores_guidance_and_fk_on_every_step_of_the_tabletop_preset():
    s, c = load_preset("tabletop")
    assert s.guidance_window == [0.5, 1.0] and s.fk_window == [0.5, 1.0]
    ns, nc = resolve_method("vls-guide-all", s, c)
    diff = {k: v for k, v in to_dict(ns).items() if to_dict(s)[k] != v}
    assert diff == {"guidance_window": [0.0, 1.0], "fk_window": [0.0, 1.0]} and nc == c


def test_no_hold_removes_only_the_grasp_hold_of_the_tabletop_preset():
    s, c = load_preset("tabletop")
    assert s.grasp_hold > 0
    ns, nc = resolve_method("vls-no-hold", s, c)
    diff = {k: v for k, v in to_dict(ns).items() if to_dict(s)[k] != v}
    assert diff == {"grasp_hold": 0.0} and nc == c


def test_baselines():
    s, c = resolve_method("base")
    assert (s.batch_size, s.guidance, s.fk, s.rbf, s.mcmc_steps, c.max_vlm_queries) == (
        1, False, False, False, 1, 0)
    assert (s.eta, s.flow_noise) == (0.0, 0.0)  # the policies' plain samplers
    s, _ = resolve_method("best-of-n", SteeringConfig(batch_size=20))
    assert (s.batch_size, s.guidance, s.fk, s.rbf, s.select) == (20, False, False, False, "best")
    s, c = resolve_method("itps")
    assert s.guidance and not s.fk and not s.rbf and not c.adaptive


def test_presets_hold_table2():
    rows = {  # B, steps, MCMC, λ_max, slope, offset, RBF coef, R_high, R_low
        "calvin": (20, 100, 4, 100.0, 25.0, 0.8, 20.0, 0.8, 0.6),
        "libero_pro": (20, 50, 1, 80.0, 25.0, 0.8, 20.0, 0.8, 0.6),
        "real_world": (10, 50, 1, 20.0, 25.0, 0.85, 20.0, 0.85, 0.6),
    }
    for name, row in rows.items():
        s, c = load_preset(name)
        assert (s.batch_size, s.num_steps, s.mcmc_steps, s.lambda_max, c.slope, c.offset,
                s.rbf_coef, c.r_high, c.r_low) == row, name
    s, _ = load_preset("calvin", ["steering.batch_size=5"])
    assert s.batch_size == 5
    with pytest.raises(ValueError, match="unknown steering preset"):
        load_preset("droid")


def test_tabletop_preset_is_loadable_and_baselines_keep_the_plain_clip():
    s, c = load_preset("tabletop")
    assert s.lambda_max > 100 and s.score_on == "x0_direct" and s.clip_x0 > 1.0
    assert (s.eta, s.flow_noise) == (1.0, 1.0)  # DDPM-like steered samplers for both policy kinds
    assert c.r_low < c.r_high
    for name in ("base", "best-of-n"):  # the frozen policy's own sampler, whatever the preset
        b, _ = resolve_method(name, s, c)
        assert (b.clip_x0, b.clip_output, b.clip_gripper) == (1.0, 1.0, None), name
    for name in ("vls", "itps", "vls-no-grad"):
        assert resolve_method(name, s, c)[0].clip_x0 == s.clip_x0, name


def test_tabletop_preset_guides_in_task_space_and_itps_keeps_the_plain_gradient():
    s, c = load_preset("tabletop")
    assert s.precondition == "task_space"
    assert resolve_method("vls-no-fk", s, c)[0].precondition == "task_space"
    assert resolve_method("itps", s, c)[0].precondition == "none"  # ITPS guides with ∇R itself


def test_config_round_trip_and_validation():
    s = SteeringConfig(rbf_kernel="median", resample="systematic", guidance_clip=0.5)
    assert from_dict(SteeringConfig, to_dict(s)) == s
    c = ControllerConfig(switching="single", single_threshold=0.7)
    assert from_dict(ControllerConfig, to_dict(c)) == c
    for bad in ({"batch_size": 0}, {"score_on": "clean"}, {"ess_threshold": 1.5},
                {"flow_noise": 2.0}, {"mcmc_steps": 0}, {"guidance_clip": -1.0}):
        with pytest.raises(ValueError, match="steering"):
            SteeringConfig(**bad)
    assert SteeringConfig().inner_steps(DiffusionSchedule()) == 4
    assert SteeringConfig().inner_steps(FlowSchedule()) == 1
    assert SteeringConfig(mcmc_steps=2).inner_steps(DiffusionSchedule()) == 2


def test_a_run_takes_its_worlds_preset_and_policy_unless_named(tmp_path):
    from vls.run_config import build_run_config

    tabletop = build_run_config(None, [])
    assert tabletop.preset == "tabletop" and tabletop.steering == load_preset("tabletop")[0]
    libero = build_run_config(None, ["task=libero_spatial/0"])
    assert libero.preset == "libero" and libero.steering == load_preset("libero")[0]
    assert libero.steering.precondition == "none"  # EE deltas are task space already
    # one bundled policy per demo set: the suite's, for its tasks and their PRO variants
    assert tabletop.checkpoint == "diffusion_touch_cube"
    assert libero.checkpoint == "diffusion_libero_spatial"
    swap = build_run_config(None, ["task=libero_spatial_swap/4", "policy=flow"])
    assert swap.checkpoint == "flow_libero_spatial" and swap.preset == "libero"
    named = build_run_config(None, ["task=libero_spatial/0", "preset=libero_pro"])
    assert named.preset == "libero_pro" and named.steering.num_steps == 50
    file = tmp_path / "run.yaml"
    file.write_text("task: libero_spatial/1\n")
    assert build_run_config(file, []).preset == "libero"
    # a recorded config keeps its resolved preset and values
    again = build_run_config(None, [], base=to_dict(named))
    assert again.preset == "libero_pro" and again.steering == named.steering

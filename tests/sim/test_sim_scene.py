"""Layouts, perturbations and object meshes."""

import numpy as np
import pytest

from sim import PERTURBATIONS, make_env
from sim.objects import DISTRACTOR_SHAPES, OOD_COLORS, TRAIN_COLORS, cube, shape_mesh
from sim.scene import (
    OOD_REGION,
    REACH_REGION,
    TRAIN_REGION,
    LayoutConfig,
    Region,
    SceneError,
    sample_layout,
)


def _layout_xy(env):
    return {n: env.object_position(n)[:2] for n in env.objects}


def test_perturbations_are_seeded():
    for p in PERTURBATIONS:
        a, b = make_env("place_cube", p, seed=11), make_env("place_cube", p, seed=11)
        assert a.objects == b.objects
        np.testing.assert_array_equal(a.observation()["objects"], b.observation()["objects"])


def test_objects_never_overlap():
    gap = LayoutConfig().min_gap
    for p in PERTURBATIONS:
        for seed in range(4):
            env = make_env("place_cube", p, seed=seed)
            specs = {o.name: o for o in env.object_specs}
            xy = _layout_xy(env)
            names = list(xy)
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    need = specs[a].footprint_radius + specs[b].footprint_radius + gap - 1e-3
                    assert np.linalg.norm(xy[a] - xy[b]) >= need, (p, seed, a, b)


def test_position_moves_task_objects_out_of_the_training_region():
    for seed in range(5):
        env = make_env("place_cube", "position", seed=seed)
        for name, (x, y) in _layout_xy(env).items():
            assert not TRAIN_REGION.contains(x, y), name
            assert OOD_REGION.contains(x, y) and REACH_REGION.contains(x, y), name


def test_distractors_are_unseen_non_box_objects():
    counts = set()
    for seed in range(10):
        env = make_env("touch_cube", "distractor", seed=seed)
        extra = [o for o in env.object_specs if o.role == "distractor"]
        counts.add(len(extra))
        for o in extra:
            assert o.shape in DISTRACTOR_SHAPES and o.kind == 2 and o.color in OOD_COLORS
            assert REACH_REGION.contains(*env.object_position(o.name)[:2])
        # the nominal objects keep their nominal places
        nominal = make_env("touch_cube", "none", seed=seed)
        for name in nominal.objects:
            np.testing.assert_allclose(env.object_position(name), nominal.object_position(name), atol=1e-9)
    assert counts == {1, 2, 3}


def test_swap_exchanges_the_targets_places():
    for seed in range(4):
        nominal = make_env("place_cube", "none", seed=seed, targets="random")
        swapped = make_env("place_cube", "swap", seed=seed, targets="random")
        assert swapped.task.targets == nominal.task.targets
        before, after = _layout_xy(nominal), _layout_xy(swapped)
        for target in swapped.task.targets.values():
            partner = [n for n in before if np.allclose(after[target], before[n], atol=1e-6)]
            assert len(partner) == 1 and partner[0] != target
            np.testing.assert_allclose(after[partner[0]], before[target], atol=1e-6)
        moved = {n for n in before if not np.allclose(before[n], after[n], atol=1e-6)}
        assert len(moved) == 4


def test_color_recolors_non_targets_and_tints_targets():
    env = make_env("place_cube", "color", seed=2, targets={"cube": "green cube", "plate": "blue plate"})
    specs = {o.name: o for o in env.object_specs}
    assert set(env.task.targets.values()) <= set(specs)
    for name, o in specs.items():
        if name in env.task.targets.values():
            assert o.color in TRAIN_COLORS and o.rgb != TRAIN_COLORS[o.color]
        else:
            assert o.color in OOD_COLORS and name == f"{o.color} {name.split()[-1]}"
    rgba = {env.geom_to_object[g]: tuple(env.model.geom_rgba[g, :3]) for g in env.geom_to_object
            if env.geom_to_object[g] in specs}
    for name, o in specs.items():
        np.testing.assert_allclose(rgba[name], o.rgb, atol=1e-6)


def test_a_scene_that_cannot_be_placed_names_the_object():
    tiny = Region(x=(0.5, 0.52), y=(0.0, 0.02))
    objects = [cube("red"), cube("green")]
    with pytest.raises(SceneError, match="could not place 'green cube'"):
        sample_layout(objects, {o.name: tiny for o in objects}, np.random.default_rng(0),
                      LayoutConfig(max_tries=5, max_restarts=2))
    with pytest.raises(ValueError, match="no sampling region for \\['green cube'\\]"):
        sample_layout(objects, {"red cube": tiny}, np.random.default_rng(0))


@pytest.mark.parametrize("shape", ["box", "plate", *DISTRACTOR_SHAPES])
def test_meshes_are_centred_and_sized(shape):
    mesh = shape_mesh(shape)
    np.testing.assert_allclose(mesh.bounds.mean(axis=0), 0, atol=1e-9)
    assert 0.005 < mesh.extents.max() < 0.25 and len(mesh.faces) >= 12


def test_object_mesh_follows_the_body():
    env = make_env("touch_cube", "distractor", seed=1)
    for name in env.objects:
        mesh = env.object_mesh(name)
        np.testing.assert_allclose(mesh.bounds.mean(axis=0)[:2], env.object_position(name)[:2], atol=0.01)
        assert abs(mesh.bounds[0, 2]) < 2e-3, name      # resting on the table

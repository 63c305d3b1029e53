"""Base-policy network, observation encoding and plain sampling (vls/policies)."""

import numpy as np
import pytest
import torch

from vls.policies import DenoisingPolicy, PolicyConfig, make_policy
from vls.policies.sampling import sample_chunk

TINY = dict(down_dims=[16, 32], obs_hidden=32, cond_dim=32, token_dim=16, time_embed_dim=16, num_train_steps=20,
            num_inference_steps=5)


def tiny(kind="diffusion", **kw):
    torch.manual_seed(0)
    return make_policy(PolicyConfig(kind=kind, **{**TINY, **kw})).eval()


def make_obs(seed=0, n_objects=3):
    rng = np.random.default_rng(seed)
    objects = np.zeros((6, 4), np.float32)
    mask = np.zeros(6, np.float32)
    objects[:n_objects, :3] = rng.uniform(-0.3, 0.6, (n_objects, 3))
    objects[:n_objects, 3] = rng.integers(0, 3, n_objects)
    mask[:n_objects] = 1
    return {
        "qpos": rng.normal(size=7).astype(np.float32), "gripper": np.ones(1, np.float32),
        "ee_pos": rng.normal(size=3).astype(np.float32), "objects": objects, "object_mask": mask,
    }


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_policy_satisfies_the_denoising_protocol(kind):
    p = tiny(kind)
    assert isinstance(p, DenoisingPolicy)
    assert p.kind == kind and p.horizon == 16 and p.action_dim == 8
    cond = p.encode(make_obs())
    assert cond.shape == (1, p.cfg.encoding_dim)
    x = torch.randn(4, 16, 8)
    out = p.model_output(x, 3 if kind == "diffusion" else 0.4, cond)
    assert out.shape == (4, 16, 8)
    assert torch.isfinite(out).all()


def test_default_config_is_a_few_million_parameters():
    p = make_policy(PolicyConfig())
    n = sum(t.numel() for t in p.parameters())
    assert 0.5e6 < n < 5e6


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_sampling_with_a_fixed_generator_is_bit_identical(kind):
    p = tiny(kind, eta=0.5, flow_noise=0.5)
    obs = make_obs()
    a = p.sample(obs, 6, generator=torch.Generator().manual_seed(7))
    b = p.sample(obs, 6, generator=torch.Generator().manual_seed(7))
    c = p.sample(obs, 6, generator=torch.Generator().manual_seed(8))
    assert a.shape == (6, 16, 8)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)


@pytest.mark.parametrize("kind", ["diffusion", "flow"])
def test_given_noise_replaces_the_initial_draw(kind):
    p = tiny(kind)
    obs = make_obs()
    noise = torch.randn(3, 16, 8, generator=torch.Generator().manual_seed(1))
    a = p.sample(obs, 3, noise=noise)
    b = p.sample(obs, 3, noise=noise.clone())
    assert torch.equal(a, b)
    with pytest.raises(ValueError, match="noise has shape"):
        p.sample(obs, 2, noise=noise)


def test_sample_trace_holds_one_clean_estimate_per_step():
    p = tiny("diffusion")
    trace = []
    sample_chunk(p, make_obs(), 2, 4, generator=torch.Generator().manual_seed(0), trace=trace)
    assert len(trace) == 4 and all(t.shape == (2, 16, 8) for t in trace)


def test_network_ignores_slot_order_and_empty_slots():
    p = tiny()
    obs = make_obs(n_objects=4)
    x = torch.randn(3, 16, 8, generator=torch.Generator().manual_seed(0))

    def out(o):
        return p.model_output(x, 7, p.encode(o))

    base = out(obs)
    perm = np.array([3, 5, 0, 2, 1, 4])
    shuffled = dict(obs, objects=obs["objects"][perm], object_mask=obs["object_mask"][perm])
    assert torch.allclose(out(shuffled), base, atol=1e-5)
    junk = dict(obs, objects=obs["objects"].copy())
    junk["objects"][4:] = 123.0  # empty slots (mask 0) hold garbage
    assert torch.allclose(out(junk), base, atol=1e-5)
    moved = dict(obs, objects=obs["objects"].copy())
    moved["objects"][0, :3] += 0.2
    assert not torch.allclose(out(moved), base, atol=1e-4)


def test_global_encoding_alone_is_also_order_invariant():
    p = tiny(token_dim=0)
    obs = make_obs(n_objects=4)
    perm = np.array([2, 0, 1, 3, 4, 5])
    shuffled = dict(obs, objects=obs["objects"][perm], object_mask=obs["object_mask"][perm])
    assert p.encode(obs).shape == (1, 32)
    assert torch.allclose(p.encode(shuffled), p.encode(obs), atol=1e-5)


def test_cond_of_another_size_is_rejected():
    p = tiny()
    with pytest.raises(ValueError, match="cond has 5 features"):
        p.model_output(torch.zeros(1, 16, 8), 3, torch.zeros(1, 5))


def test_encoder_accepts_scenes_without_objects_and_batches():
    p = tiny()
    empty = make_obs(n_objects=0)
    assert torch.isfinite(p.encode(empty)).all()
    assert torch.isfinite(p.model_output(torch.randn(2, 16, 8), 3, p.encode(empty))).all()
    obs = [make_obs(i) for i in range(3)]
    batched = {k: np.stack([o[k] for o in obs]) for k in obs[0]}
    cond = p.encode(batched)
    assert cond.shape == (3, p.cfg.encoding_dim)
    assert torch.allclose(cond[1], p.encode(obs[1])[0], atol=1e-5)


def test_observation_shape_mismatch_names_the_key():
    p = tiny()
    obs = make_obs()
    bad = dict(obs, objects=np.zeros((8, 4), np.float32))
    with pytest.raises(ValueError, match="'objects' has shape"):
        p.encode(bad)
    with pytest.raises(ValueError, match="lacks"):
        p.encode({k: v for k, v in obs.items() if k != "qpos"})


def test_normalizer_round_trip_and_range():
    p = tiny()
    g = torch.Generator().manual_seed(0)
    actions = torch.rand(50, 16, 8, generator=g) * 3 - 1
    actions[..., 7] = 1.0  # a constant dimension must not divide by zero
    proprio = torch.randn(50, 11, generator=g)
    objects = torch.randn(50, 6, 4, generator=g)
    p.normalizer.fit(actions, proprio, objects, torch.ones(50, 6))
    n = p.normalize(actions)
    assert n[..., :7].min() >= -1 - 1e-6 and n[..., :7].max() <= 1 + 1e-6
    assert torch.allclose(n[..., 7], torch.zeros(()))
    assert torch.allclose(p.unnormalize(n), actions, atol=1e-5)


def test_config_validation_says_what_is_wrong():
    with pytest.raises(ValueError, match="n_action_steps"):
        PolicyConfig(n_action_steps=20)
    with pytest.raises(ValueError, match="divisible"):
        PolicyConfig(horizon=10, down_dims=[32, 64, 128])
    with pytest.raises(ValueError, match="kind"):
        PolicyConfig(kind="gan")
    with pytest.raises(ValueError, match="activation"):
        PolicyConfig(activation="relu")


def test_activation_option_swaps_every_activation_and_keeps_the_weights_layout():
    mish, silu = tiny(), tiny(activation="silu")
    kinds = lambda p: {type(m) for m in p.modules()} & {torch.nn.Mish, torch.nn.SiLU}  # noqa: E731
    assert kinds(mish) == {torch.nn.Mish} and kinds(silu) == {torch.nn.SiLU}
    silu.load_state_dict(mish.state_dict())  # same parameters: only the nonlinearity differs
    obs, g = make_obs(), lambda: torch.Generator().manual_seed(0)
    a, b = mish.sample(obs, 2, generator=g()), silu.sample(obs, 2, generator=g())
    assert a.shape == b.shape and not torch.allclose(a, b)


def test_policies_register_by_kind_and_unknown_kinds_name_the_known_ones():
    from vls.policies import POLICIES, register_policy
    from vls.policies.diffusion import DiffusionPolicy
    from vls.policies.flow import FlowPolicy

    assert POLICIES["diffusion"] is DiffusionPolicy and POLICIES["flow"] is FlowPolicy
    assert DiffusionPolicy.kind == "diffusion" and FlowPolicy.kind == "flow"
    with pytest.raises(ValueError, match=r"choose from \['diffusion', 'flow'"):
        PolicyConfig(kind="gan")
    with pytest.raises(ValueError, match="already registered"):
        register_policy("flow")(FlowPolicy)

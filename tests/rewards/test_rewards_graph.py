"""Layer 3: graph description, validation and replay (run on the project's own test programs)."""

from __future__ import annotations

import copy
import json

import pytest
import torch
from conftest import K, T, corpus_files

from rewards.graph import (
    ATEN_OPS,
    GraphError,
    GraphLimits,
    GraphTooLarge,
    IndexOutOfRange,
    ReplayGraph,
    describe_graph,
    remove_internal_mutations,
    resolve_op,
    trace_stage,
)
from rewards.probe import FORM_SCALE, particle_batch, per_particle_direct
from rewards.static_check import check_source, compile_checked


def load_stage(path, index=1):
    checked = check_source(path.read_text())
    return compile_checked(checked, torch)[checked.stage_names[index - 1]]


def scene(B=6, dtype=torch.float64, seed=0):
    gen = torch.Generator().manual_seed(seed)
    keypoints = torch.rand(K, 3, generator=gen, dtype=dtype)
    traj = torch.rand(B, T, 3, generator=gen, dtype=dtype)
    return keypoints, traj


def form_of(path) -> str:
    return "sum" if "sum_over_batch" in path.stem else "mean"


def described(fn, form="mean"):
    keypoints, traj = scene(B=1, dtype=torch.float32, seed=99)
    one = particle_batch(traj[0]).contiguous()
    return trace_stage(fn, keypoints, one, scale=FORM_SCALE[form])


@pytest.mark.parametrize("path", corpus_files("valid"), ids=lambda p: p.stem)
def test_replay_equals_direct_execution(path):
    """Per-particle replay vs. the function run on each particle alone: values and
    gradients to 1e-6 in float64, on inputs the trace never saw."""
    checked = check_source(path.read_text())
    namespace = compile_checked(checked, torch)
    form = form_of(path)
    for name in checked.stage_names:
        fn = namespace[name]
        graph = ReplayGraph.from_dict(json.loads(json.dumps(described(fn, form))))
        keypoints, traj = scene(seed=len(name) + len(path.stem))
        x = traj.clone().requires_grad_(True)
        replay = graph.per_particle(keypoints, x)
        (g_replay,) = torch.autograd.grad(replay.sum(), x)
        y = traj.clone().requires_grad_(True)
        direct = per_particle_direct(fn, keypoints, y, form)
        (g_direct,) = torch.autograd.grad(direct.sum(), y)
        assert replay.shape == (traj.shape[0],) and replay.dtype == torch.float64
        torch.testing.assert_close(graph.per_particle_vmap(keypoints, traj), replay.detach(),
                                   rtol=0, atol=1e-12)
        torch.testing.assert_close(replay, direct, rtol=0, atol=1e-6)
        torch.testing.assert_close(g_replay, g_direct, rtol=0, atol=1e-6)
        # the program's own batch value is the mean (paper) or the sum of the per-particle values
        combined = replay.sum() if form == "sum" else replay.mean()
        torch.testing.assert_close(fn(keypoints, traj), combined, rtol=0, atol=1e-6)
        # and each particle's gradient is B times that of the batch mean (paper form)
        if form == "mean":
            z = traj.clone().requires_grad_(True)
            (g_mean,) = torch.autograd.grad(fn(keypoints, z), z)
            torch.testing.assert_close(g_replay, traj.shape[0] * g_mean, rtol=0, atol=1e-6)


def test_float32_replay_as_traced():
    fn = load_stage(corpus_files("valid")[0])
    graph = ReplayGraph.from_dict(described(fn))
    assert graph.particle_batch == 2 and graph.scale == 1.0
    keypoints, traj = scene(B=1, dtype=torch.float32, seed=3)
    both = particle_batch(traj[0])
    out = graph(keypoints, both)
    assert out.dim() == 0 and out.dtype == torch.float32
    torch.testing.assert_close(out, fn(keypoints, both), rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="graph input traj"):
        graph(keypoints, traj)


def test_internal_mutations_become_functional():
    from torch.fx.experimental.proxy_tensor import make_fx

    def cos_sim(keypoints, traj):
        return torch.nn.functional.cosine_similarity(traj[:, 0], traj[:, -1], dim=-1).mean()

    keypoints, traj = scene(B=1, dtype=torch.float32)
    gm = make_fx(cos_sim)(keypoints, traj)
    assert any(str(n.target).startswith("aten.clamp_min_") for n in gm.graph.nodes)
    remove_internal_mutations(gm)
    desc = describe_graph(gm)
    assert not any(n["op"].split(".")[1].endswith("_") for n in desc["nodes"])
    torch.testing.assert_close(ReplayGraph.from_dict(desc)(keypoints, traj), cos_sim(keypoints, traj))


def test_mutating_an_input_is_refused():
    from torch.fx.experimental.proxy_tensor import make_fx

    def mutate(keypoints, traj):
        return traj.clone().sum() + keypoints.mul_(2.0).sum()

    gm = make_fx(mutate)(*scene(B=1, dtype=torch.float32))
    with pytest.raises(GraphError, match="modifies an input"):
        remove_internal_mutations(gm)


@pytest.fixture(scope="module")
def good_description():
    return described(load_stage(corpus_files("valid")[1]))


def tampered(desc, edit):
    desc = copy.deepcopy(desc)
    edit(desc)
    return desc


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["nodes"][0].update(op="aten.copy_.default"), "allowlist"),
    (lambda d: d["nodes"][0].update(op="aten.rand.default"), "allowlist"),
    (lambda d: d["nodes"][0].update(op="prims.add.default"), "ATen"),
    (lambda d: d["nodes"][0].update(op="aten.add.out"), "out="),
    (lambda d: d["nodes"][0].update(op="builtins.eval"), "ATen"),
    (lambda d: d["nodes"][0]["args"].insert(0, {"ref": d["nodes"][-1]["name"]}), "unknown or later"),
    (lambda d: d["nodes"][0]["args"].append({"pickle": "x"}), "bad argument"),
    (lambda d: d["nodes"][0]["args"].append({"str": "os.system('x')"}), "option word"),
    (lambda d: d["nodes"][0]["kwargs"].update(dtype={"dtype": "object"}), "unknown dtype"),
    (lambda d: d.update(format="pickle"), "not a"),
    (lambda d: d.update(output="nowhere"), "unknown node"),
    (lambda d: d["inputs"].append({"name": "z", "shape": [1]}), "two inputs"),
    (lambda d: d["nodes"].append({"name": "n0", "op": "aten.neg.default", "args": []}), "duplicate"),
])
def test_tampered_descriptions_are_refused(good_description, edit, match):
    with pytest.raises(GraphError, match=match):
        ReplayGraph.from_dict(tampered(good_description, edit))


def test_size_limits(good_description):
    with pytest.raises(GraphTooLarge):
        ReplayGraph.from_dict(good_description, GraphLimits(max_nodes=3))
    big = tampered(good_description, lambda d: d["constants"].update(
        c99={"dtype": "float32", "shape": [10 ** 7], "data": []}))
    with pytest.raises(GraphTooLarge):
        ReplayGraph.from_dict(big)
    huge = tampered(good_description, lambda d: d["nodes"][0].update(shape=[10 ** 6, 10 ** 6]))
    with pytest.raises(GraphTooLarge):
        ReplayGraph.from_dict(huge)


def test_op_table_has_no_side_effect_ops():
    for packet in ATEN_OPS:
        assert not (packet.endswith("_") and not packet.startswith("_")), packet
        assert "rand" not in packet and "copy_" not in packet and packet != "_local_scalar_dense"
    assert resolve_op("aten.mul.Tensor") is torch.ops.aten.mul.Tensor
    with pytest.raises(GraphError):
        resolve_op("aten._local_scalar_dense.default")


def test_batched_graph_cache_matches_vmap_and_falls_back_inside_transforms():
    fn = load_stage(corpus_files("valid")[2])
    graph = ReplayGraph.from_dict(described(fn))
    keypoints = torch.rand(K, 3)
    for B in (3, 20, 3):
        traj = torch.rand(B, T, 3, requires_grad=True)
        fast = graph.per_particle(keypoints, traj)
        (g_fast,) = torch.autograd.grad(fast.sum(), traj)
        ref = graph.per_particle_vmap(keypoints, traj)
        (g_ref,) = torch.autograd.grad(ref.sum(), traj)
        torch.testing.assert_close(fast, ref, rtol=0, atol=1e-7)
        torch.testing.assert_close(g_fast, g_ref, rtol=0, atol=1e-7)
    assert sum(1 for v in graph._batched.values() if v) == 2  # one per batch size
    traj = torch.rand(5, T, 3)
    g_func = torch.func.grad(lambda t: graph.per_particle(keypoints, t).sum())(traj)
    x = traj.clone().requires_grad_(True)
    (g_auto,) = torch.autograd.grad(graph.per_particle(keypoints, x).sum(), x)
    torch.testing.assert_close(g_func, g_auto, rtol=0, atol=1e-7)


def traced(fn, K_=K, seed=0):
    """Trace ``fn`` on fixed random inputs: tracing runs ``fn`` for real, so an index that
    is out of range on this draw would raise before the static range check is reached."""
    gen = torch.Generator().manual_seed(seed)
    keypoints = torch.rand(K_, 3, generator=gen)
    traj = torch.rand(1, T, 3, generator=gen)
    return trace_stage(fn, keypoints, particle_batch(traj[0]).contiguous())


def test_recorded_shapes_are_checked_on_meta_before_anything_runs(good_description):
    lying = tampered(good_description, lambda d: d["nodes"][-1].update(shape=[7]))
    with pytest.raises(GraphError, match="recorded shape"):
        ReplayGraph.from_dict(lying)
    graph = ReplayGraph.from_dict(good_description)
    assert graph.cost.nodes == graph.num_ops and 0 < graph.cost.elements < graph.cost.work


@pytest.mark.parametrize("fn", [
    lambda k, a: k.repeat_interleave((k[:, 0] * 3).long(), dim=0).sum() + a.sum(),
    lambda k, a: k[k[:, 0] > 0.5].sum() + a.sum(),
], ids=["repeat_interleave_by_tensor", "boolean_mask"])
def test_data_dependent_sizes_are_refused(fn):
    with pytest.raises(GraphTooLarge, match="depends on data|depend on the"):
        ReplayGraph.from_dict(traced(fn))


def test_work_counts_matrix_products():
    def bmm(k, a):
        x = a.reshape(2, 1, -1)[:, :, :1].expand(-1, 60, 60)
        return torch.bmm(x, x).mean() + a.sum()

    description = traced(bmm)
    cost = ReplayGraph.from_dict(description).cost
    assert cost.work >= 2 * 2 * 60 ** 3  # 2 FLOPs per multiply-add, batch of two
    with pytest.raises(GraphTooLarge, match="FLOPs"):
        ReplayGraph.from_dict(description, GraphLimits(max_work=cost.work - 1))


@pytest.mark.parametrize("fn, ok", [
    (lambda k, a: k[torch.tensor([3, 14])].sum() + a.sum(), True),
    (lambda k, a: k[(a[:, 0, 0] * 10).long().clamp(0, 14)].sum() + a.sum(), True),
    (lambda k, a: k[torch.cdist(a[:, -1], k).argmin(dim=-1)].sum() + a.sum(), True),
    (lambda k, a: k[torch.sort(k[:, 2]).indices[:3]].sum() + a.sum(), True),
    (lambda k, a: k[(a[:, 0, 0] * 100).long() % 15].sum() + a.sum(), True),
    (lambda k, a: k.index_select(0, torch.arange(0, 15, 2)).sum() + a.sum(), True),
    (lambda k, a: k[(a[:, 0, 0] * 10).long()].sum() + a.sum(), False),
    (lambda k, a: k[torch.norm(a, dim=-1).argmin(dim=1)].sum() + a.sum(), False),  # T > K
    (lambda k, a: k[torch.tensor([-15, -1])].sum() + a.sum(), True),
    (lambda k, a: torch.gather(k, 0, (a[:, :3, :] * 9).long().clamp(max=20)[0]).sum(), False),
    (lambda k, a: k[(a[:, 0, 0] * 10).clamp(0, 14).long()].sum() + a.sum(), False),  # NaN
    (lambda k, a: k[torch.div(a[:, 0, 0].long() % 15 * 2 ** 62, 2 ** 62,
                              rounding_mode="floor")].sum() + a.sum(), False),
], ids=["constant", "clamped", "argmin_of_dim", "sort_indices", "remainder", "arange",
        "from_trajectory", "argmin_of_longer_dim", "negative_wraps", "half_clamped",
        "float_clamped_then_cast", "int64_overflow"])
def test_indices_must_be_provably_in_range(fn, ok):
    description = traced(fn)
    if ok:
        ReplayGraph.from_dict(description)
    else:
        with pytest.raises(IndexOutOfRange, match="clamp it first"):
            ReplayGraph.from_dict(description)

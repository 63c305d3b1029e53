"""Layer 1: the static gate (AST only, nothing executed)."""

from __future__ import annotations

import ast

import pytest

from rewards import REASONS, ProgramRejected
from rewards.static_check import StaticLimits, check_source

PAPER = '''\
# Task breakdown:
# Stage 1: reach keypoint 0
num_stages = 1

### stage 1 guidance
def stage1_guidance(keypoints, action_sequence):
    """Docstrings are fine."""
    T = action_sequence.shape[1]
    timesteps = torch.arange(T, device=action_sequence.device)
    weights = torch.where(timesteps >= int(0.7 * T), torch.tensor(3.0, device=action_sequence.device),
        torch.tensor(1.0, device=action_sequence.device))
    target_pos = keypoints[torch.tensor([0], dtype=torch.long, device=keypoints.device)][0]
    all_dists = torch.norm(action_sequence - target_pos, dim=-1)
    reward = -(all_dists ** 2 * weights).sum(dim=1)
    return reward.mean() # MUST return scalar!
'''


def rejected(source: str, **kw) -> ProgramRejected:
    with pytest.raises(ProgramRejected) as info:
        check_source(source, **kw)
    assert info.value.reason in REASONS
    return info.value


def stage(body: str) -> str:
    lines = "\n".join("    " + line for line in body.strip().splitlines())
    return f"num_stages = 1\n\ndef stage1_guidance(keypoints, action_sequence):\n{lines}\n"


def test_paper_format_passes_and_keeps_names():
    checked = check_source(PAPER)
    assert checked.num_stages == 1
    assert checked.stage_names == ("stage1_guidance",)
    assert checked.param_names["stage1_guidance"] == ("keypoints", "action_sequence")


def test_rejection_names_line_and_column():
    src = stage("x = action_sequence.sum()\ny = x.__class__\nreturn x")
    rej = rejected(src)
    assert rej.reason == "forbidden"
    assert (rej.line, rej.col) == (5, 9)
    assert rej.message.startswith("line 5, column 9: ")
    assert "__class__" in rej.message


def test_syntax_error_position():
    rej = rejected("num_stages = 1\ndef stage1_guidance(k, a):\n    return (a\n")
    assert rej.reason == "syntax" and rej.line == 3


@pytest.mark.parametrize("body, word", [
    ("x = torch.load(action_sequence)\nreturn x", "torch.load"),
    ("x = torch.linalg.inv(keypoints)\nreturn x.sum()", "torch.linalg.inv"),
    ("x = action_sequence.exp_()\nreturn x.sum()", "in place"),
    ("x = action_sequence.item()\nreturn x", ".item"),
    ("x = torch.norm(action_sequence, dim=-1, out=keypoints)\nreturn x.sum()", "out="),
    ("x = [action_sequence][0]\nx[0] = 1.0\nreturn x.sum()", "in place"),
    ("x = 'hi'\nreturn action_sequence.sum()", "string"),
    ("x = getattr(action_sequence, 'sum')\nreturn x()", "getattr"),
])
def test_forbidden_constructs(body, word):
    rej = rejected(stage(body))
    assert rej.reason == "forbidden"
    assert word in rej.message


def test_forbidden_call_inside_expression_statement_is_named():
    rej = rejected(stage("torch.save(action_sequence, keypoints)\nreturn action_sequence.sum()"))
    assert "torch.save" in rej.message


def test_einsum_equation_is_the_only_string_allowed():
    ok = stage('y = torch.einsum("btc,c->bt", action_sequence, keypoints[0])\nreturn y.mean()')
    check_source(ok)
    bad = stage('y = torch.einsum("{0.__class__}", action_sequence)\nreturn y.mean()')
    assert rejected(bad).reason == "forbidden"


def test_augmented_assignment_is_rewritten_out_of_place():
    checked = check_source(stage("r = action_sequence.sum()\nr += 1.0\nreturn r"))
    fn = checked.tree.body[1]
    assert not any(isinstance(n, ast.AugAssign) for n in ast.walk(fn))
    assign = fn.body[1]
    assert isinstance(assign, ast.Assign) and isinstance(assign.value, ast.BinOp)
    assert assign.lineno == 5  # original line numbers survive the rewrite


def test_size_limits_are_resource_rejections():
    limits = StaticLimits(max_chars=200)
    assert rejected(PAPER, limits=limits).reason == "resource"
    assert rejected(stage("x = torch.zeros(10 ** 12)\nreturn x.sum()")).reason == "resource"
    assert rejected(stage("x = torch.zeros(1000000000000)\nreturn x.sum()")).reason == "resource"


@pytest.mark.parametrize("source, reason", [
    ("", "structure"),
    ("num_stages = 0\n", "structure"),
    ("num_stages = 1\ndef stage2_guidance(k, a):\n    return a.sum()\n", "structure"),
    ("num_stages = 1\ndef stage1_guidance(k):\n    return k.sum()\n", "structure"),
    ("num_stages = 1\nasync def stage1_guidance(k, a):\n    return a.sum()\n", "structure"),
    ("num_stages = 1\ndef stage1_guidance(torch, a):\n    return torch.norm(a)\n", "structure"),
    ("num_stages = 1\ndef stage1_guidance(len, a):\n    return a.sum()\n", "structure"),
    ("import os\nnum_stages = 1\n", "forbidden"),
])
def test_structure_and_import_reasons(source, reason):
    assert rejected(source).reason == reason


def test_rejected_is_plain_data_and_picklable():
    import pickle

    rej = rejected(stage("x = eval('1')\nreturn x"))
    again = pickle.loads(pickle.dumps(rej))
    assert again.to_dict() == rej.to_dict()
    assert ProgramRejected.from_dict(rej.to_dict()).message == rej.message
    with pytest.raises(ValueError, match="unknown rejection reason"):
        ProgramRejected("bogus", "x")


@pytest.mark.parametrize("expression", [
    " * ".join(["99999999"] * 41),         # a product of big literals
    "99999999 ** 64",                       # one big power
    "(2 ** 60) ** 60 // 3",                 # a power of a power
])
def test_huge_integer_constants_are_clean_rejections(expression):
    """Folding stops at the limit: no OverflowError, no huge integer, a short message."""
    rej = rejected(stage(f"n = {expression}\nreturn action_sequence.sum() * 0 + n"))
    assert rej.reason == "resource" and len(rej.message) < 300
    assert "exceeds" in rej.message and rej.line == 4


def test_comprehension_variables_live_only_inside():
    check_source(stage("a = [i * 2 for i in range(3)]\n"
                       "b = [x + i for x in a for i in range(2) if x > i]\n"
                       "return action_sequence.sum() * len(b)"))
    rej = rejected(stage("a = [num_stages for num_stages in range(2)]\n"
                         "return action_sequence.sum() * num_stages"))
    assert rej.reason == "forbidden" and "num_stages" in rej.message and rej.line == 5


@pytest.mark.parametrize("body, word", [
    ("def f(x):\n    return x\nreturn action_sequence.sum()", "nested functions"),
    ("len = action_sequence.sum\nreturn len()", "cannot be rebound"),
    ("torch = 1\nreturn action_sequence.sum()", "cannot be rebound"),
    ("x = torch.norm(action_sequence, 2, -1, False, keypoints)\nreturn x.sum()", "positional"),
    ("x = torch.nn.functional.relu(action_sequence, True)\nreturn x.sum()", "positional"),
    ("x = torch.zeros(3, device=0)\nreturn action_sequence.sum() + x.sum()", "device"),
    ("x = action_sequence.to(0)\nreturn x.sum()", "device"),
])
def test_scope_and_argument_holes_are_closed(body, word):
    rej = rejected(stage(body))
    assert rej.reason == "forbidden" and word in rej.message


def test_new_tensor_takes_number_literals_only():
    check_source(stage("x = action_sequence.new_tensor([[1.0, -2], (3, 4.5)])\n"
                       "return (action_sequence * x.sum()).sum()"))
    for data in ("[action_sequence.sum()]", "keypoints", "[1.0, keypoints[0, 0]]"):
        rej = rejected(stage(f"x = action_sequence.new_tensor({data})\nreturn x.sum()"))
        assert rej.reason == "contract" and "outside the traced graph" in rej.message


def test_program_torch_holds_only_the_allowlist():
    import torch

    from rewards.static_check import TORCH_PATHS, program_torch

    namespace = program_torch(torch)
    assert not hasattr(namespace, "load") and not hasattr(namespace, "ops")
    assert namespace.nn.functional.softmax is torch.nn.functional.softmax
    assert set(vars(namespace)) <= {p.split(".")[0] for p in TORCH_PATHS}
    assert namespace.tensor([1.0, 2.0]).tolist() == [1.0, 2.0]
    with pytest.raises(ProgramRejected, match="outside the traced graph"):
        namespace.tensor([torch.ones(())])
    with pytest.raises(ProgramRejected, match="outside the traced graph"):
        namespace.as_tensor(((1.0, torch.ones(())),))

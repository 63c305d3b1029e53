"""Layer 1 of the sandbox: a static gate on the syntax tree of a reward program.

Runs in the parent on the AST only; nothing of the program is executed here. A program passes
when:

- it is small (characters, lines, AST nodes, nesting depth, literal sizes);
- its top level holds only an optional docstring, ``num_stages = N`` (an int literal) and the
  functions ``stage1_guidance`` .. ``stageN_guidance``, each taking exactly two positional
  parameters (``keypoints``, ``action_sequence`` in the paper's format), without defaults,
  annotations or decorators, and each returning a value;
- every node inside the stage functions is of an allowed type (no imports, ``while``, ``try``,
  ``with``, ``lambda``, nested functions, generators, ``global``, dicts, f-strings, ...);
- every name is a parameter, a local variable, ``torch`` (only as the root of an allowed dotted
  path such as ``torch.norm`` or ``torch.nn.functional.softmax``) or an allowed builtin;
- every other attribute is an allowed tensor method or property (no ``_``-prefixed attribute,
  no ``item``/``numpy``/``tolist``/``backward``/...), no in-place method (trailing ``_``),
  no assignment to attributes or subscripts, no ``out=`` or ``**kwargs`` arguments;
- string constants appear only as docstrings or as a plain ``torch.einsum`` equation;
- names follow Python's scopes: a comprehension's variable exists only inside it, and no
  builtin or ``torch`` may be rebound; no nested ``def``;
- ``out``/``inplace`` cannot be passed positionally either (``POSITIONAL_LIMITS``), and a
  device is never a literal: ``device=`` and ``.to(...)`` take ``x.device``/``x.dtype`` or a
  ``torch.<dtype>`` only (``device=0`` would mean CUDA without saying so).

Constant folding of integer expressions stops as soon as a value passes ``max_int``, so no
literal arithmetic can make the gate itself slow or crash. ``compile_checked`` gives the
program a ``torch`` that holds only ``TORCH_PATHS``, whose ``torch.tensor``/``torch.as_tensor``
refuse tensor data (they would copy values outside the tracer and freeze them into the graph);
``x.new_tensor`` takes number literals only (checked here). Both are ``contract`` rejections.

``check_source`` returns a ``CheckedProgram`` whose tree has augmented assignments rewritten
out-of-place (``x += y`` becomes ``x = x + y``, so no tensor is modified in place), or raises
``ProgramRejected`` with the reason and the line/column (1-based) of the offending node.
"""

from __future__ import annotations

import ast
import logging
import re
from dataclasses import dataclass

from rewards.errors import ProgramRejected

STAGE_RE = re.compile(r"^stage([1-9][0-9]?)_guidance$")
EINSUM_RE = re.compile(r"^[a-zA-Z.,\->\s]{1,64}$")
PROGRAM_FILENAME = "<reward program>"
logger = logging.getLogger(__name__)

# Dotted paths below ``torch`` a program may use: pure tensor math, creation and constants.
# Absent on purpose: load/save/from_file, ops, hub, compile, jit, set_* and manual_seed,
# from_numpy/numpy bridges, empty (uninitialised memory), distributed, cuda, backends, utils.
TORCH_PATHS = frozenset("""
abs acos asin atan atan2 add sub subtract mul multiply div divide true_divide neg negative pow
exp exp2 log log2 log10 log1p expm1 sqrt rsqrt square sin cos tan sinh cosh tanh asinh acosh
atanh sigmoid softmax log_softmax logsumexp clamp clip clamp_min clamp_max minimum maximum fmin
fmax min max amin amax where sum mean prod norm cdist dist cumsum cumprod stack cat concat
concatenate hstack vstack arange linspace zeros ones zeros_like ones_like full full_like tensor
as_tensor eye einsum matmul mm bmm dot inner outer cross sign sgn floor ceil round trunc frac
argmin argmax topk sort argsort gather index_select squeeze unsqueeze reshape flatten transpose
permute flip diff std var all any logical_and logical_or logical_not logical_xor gt lt ge le eq
ne greater less greater_equal less_equal isfinite isnan isinf nan_to_num hypot lerp erf relu
cosine_similarity rand rand_like randn randn_like median quantile diag tril triu roll movedim
narrow split chunk unbind broadcast_to tile repeat_interleave atleast_1d deg2rad rad2deg
remainder fmod reciprocal masked_fill heaviside addcmul xlogy
float32 float64 float16 bfloat16 float double half long int64 int32 int bool uint8 pi e inf nan
linalg.norm linalg.vector_norm linalg.cross linalg.vecdot linalg.matmul
nn.functional.softmax nn.functional.log_softmax nn.functional.relu nn.functional.softplus
nn.functional.normalize nn.functional.cosine_similarity nn.functional.sigmoid
nn.functional.smooth_l1_loss nn.functional.mse_loss nn.functional.huber_loss
""".split())

# Tensor (and shape/device/dtype) attributes callable or readable on any value.
TENSOR_ATTRS = frozenset("""
shape device dtype ndim T mT
size dim numel
abs acos asin atan atan2 add sub subtract mul multiply div divide neg pow exp log log1p expm1
sqrt rsqrt square sin cos tan tanh sigmoid softmax log_softmax logsumexp clamp clip clamp_min
clamp_max minimum maximum min max amin amax sum mean prod norm cumsum std var all any
matmul mm bmm dot cross sign floor ceil round trunc frac argmin argmax topk sort argsort
gather index_select squeeze unsqueeze reshape view view_as reshape_as flatten transpose permute
flip diff expand expand_as repeat repeat_interleave unbind split chunk narrow roll movedim
float double long int bool half to contiguous clone detach masked_fill where relu
logical_and logical_or logical_not gt lt ge le eq ne isfinite isnan nan_to_num lerp erf
reciprocal remainder fmod hypot new_zeros new_ones new_full new_tensor zeros_like ones_like
is_floating_point values indices
""".split())

BUILTINS = frozenset(
    "range len min max abs float int round sum enumerate zip list tuple bool reversed".split()
)

KWARGS = frozenset("""
dim keepdim dtype device p min max correction unbiased descending k largest sorted input other
exponent alpha diagonal start end step steps beta threshold eps nan posinf neginf requires_grad
index decimals offset dim0 dim1 dims size fill_value value sizes weight reduction delta
compute_mode ord stable source destination split_size_or_sections chunks shifts x1 x2 q
interpolation tau
""".split())

# Tensor methods whose names suggest something harmless but which leave the tensor graph or
# touch state: named in the message so the fix is obvious.
LEAVES_GRAPH = {
    "item": "returns a Python number (the reward would not be differentiable)",
    "tolist": "returns Python numbers (the reward would not be differentiable)",
    "numpy": "is a NumPy bridge",
    "backward": "runs autograd; the sandbox computes gradients itself",
    "data": "detaches from autograd",
    "grad": "reads autograd state",
    "register_hook": "installs a callback",
    "storage": "exposes raw memory",
    "untyped_storage": "exposes raw memory",
    "type": "converts through strings",
    "format": "formats strings",
    "cuda": "moves to a device the program should not choose",
    "cpu": "moves to a device the program should not choose",
}
LAUNDERING = ("copies values outside the traced graph, so the reward would not follow the "
              "trajectory; use the tensor itself, torch.stack([...]) to combine tensors, or "
              "number literals only")

# Most positional arguments of the allowed Python-level torch functions whose later positional
# slots are ``out``, ``inplace`` or deprecated flags (the C++ ones take those by keyword only).
POSITIONAL_LIMITS = {
    "norm": 4, "nn.functional.normalize": 4, "nn.functional.relu": 1,
    "nn.functional.softmax": 2, "nn.functional.log_softmax": 2,
    "nn.functional.mse_loss": 2, "nn.functional.smooth_l1_loss": 2,
}
# Calls whose positional arguments may only be a dtype or a device (``.to(0)`` means cuda:0).
DTYPE_OR_DEVICE_ONLY = frozenset({"to"})

ALLOWED_NODES = (
    ast.Return, ast.Assign, ast.AugAssign,
    ast.Expr, ast.If, ast.For, ast.Break, ast.Continue, ast.Pass, ast.BoolOp, ast.And, ast.Or,
    ast.BinOp, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.FloorDiv, ast.Mod, ast.Pow, ast.MatMult,
    ast.BitAnd, ast.BitOr, ast.BitXor, ast.Invert,
    ast.UnaryOp, ast.USub, ast.UAdd, ast.Not, ast.Compare, ast.Eq, ast.NotEq, ast.Lt, ast.LtE,
    ast.Gt, ast.GtE, ast.Is, ast.IsNot, ast.In, ast.NotIn, ast.IfExp, ast.Call, ast.keyword,
    ast.Attribute, ast.Subscript, ast.Slice, ast.Name, ast.Load, ast.Store, ast.Constant,
    ast.List, ast.Tuple, ast.ListComp, ast.comprehension,
)

NODE_HINTS = {
    "Import": "imports are not allowed: `torch` is already available as a name",
    "ImportFrom": "imports are not allowed: `torch` is already available as a name",
    "While": "`while` loops are not allowed; use tensor operations (or `for i in range(n)`)",
    "Try": "`try` blocks are not allowed",
    "With": "`with` blocks are not allowed",
    "Lambda": "`lambda` is not allowed; write the expression inline",
    "FunctionDef": "nested functions are not allowed; each stage must be self-contained",
    "GeneratorExp": "generator expressions are not allowed; use a list comprehension",
    "Global": "`global` is not allowed", "Nonlocal": "`nonlocal` is not allowed",
    "Dict": "dict literals are not allowed", "Set": "set literals are not allowed",
    "JoinedStr": "f-strings are not allowed", "Delete": "`del` is not allowed",
    "Starred": "`*` unpacking is not allowed", "NamedExpr": "`:=` is not allowed",
    "Yield": "`yield` is not allowed", "Await": "`await` is not allowed",
    "ClassDef": "classes are not allowed", "Assert": "`assert` is not allowed",
    "Raise": "`raise` is not allowed",
}


@dataclass(frozen=True)
class StaticLimits:
    """Size limits of the static gate; exceeding one is a ``resource`` rejection."""

    max_chars: int = 20_000
    max_lines: int = 600
    max_nodes: int = 8_000
    max_depth: int = 48
    max_stages: int = 8
    max_int: int = 10**8

    def __post_init__(self):
        for name in ("max_chars", "max_lines", "max_nodes", "max_depth", "max_stages", "max_int"):
            if getattr(self, name) < 1:
                raise ValueError(f"StaticLimits.{name} must be >= 1, got {getattr(self, name)}")


@dataclass
class CheckedProgram:
    """A program that passed the static gate.

    ``tree`` is the normalized module (augmented assignments rewritten out-of-place) with the
    original line numbers; compile it with ``filename=PROGRAM_FILENAME``.
    """

    source: str
    tree: ast.Module
    num_stages: int
    stage_names: tuple[str, ...]
    param_names: dict[str, tuple[str, str]]


def _where(node: ast.AST | None) -> tuple[int | None, int | None]:
    if node is None or not hasattr(node, "lineno"):
        return None, None
    return node.lineno, node.col_offset + 1


def reject(reason: str, message: str, node: ast.AST | None = None, *,
           line: int | None = None, col: int | None = None, stage: int | None = None):
    """Raise ProgramRejected with the node's position prefixed to the message."""
    if node is not None:
        line, col = _where(node)
    prefix = ""
    if line is not None:
        prefix = f"line {line}" + (f", column {col}" if col is not None else "") + ": "
    raise ProgramRejected(reason, prefix + message, line=line, col=col, stage=stage)


def check_source(source: str, limits: StaticLimits | None = None) -> CheckedProgram:
    """Run the static gate on ``source``; return the checked program or raise ProgramRejected."""
    limits = limits or StaticLimits()
    if not isinstance(source, str):
        raise TypeError(f"reward program source must be str, got {type(source).__name__}")
    try:
        return _check(source, limits)
    except ProgramRejected:
        raise
    except Exception as exc:  # noqa: BLE001 - a fault of the gate itself: fail closed
        logger.exception("static gate failed on a program; rejecting it")
        reason = "resource" if isinstance(exc, (RecursionError, MemoryError)) else "forbidden"
        reject(reason, f"the static gate could not analyse this program ({type(exc).__name__}"
               f": {str(exc)[:160]}); write it more simply.")


def _check(source: str, limits: StaticLimits) -> CheckedProgram:
    if len(source) > limits.max_chars:
        reject("resource", f"program has {len(source)} characters; the limit is "
               f"{limits.max_chars}. Write shorter stage functions.")
    n_lines = source.count("\n") + 1
    if n_lines > limits.max_lines:
        reject("resource", f"program has {n_lines} lines; the limit is {limits.max_lines}.")
    try:
        tree = ast.parse(source, filename=PROGRAM_FILENAME, mode="exec")
    except SyntaxError as exc:
        reject("syntax", f"{exc.msg}", line=exc.lineno, col=exc.offset)
    except (ValueError, MemoryError, RecursionError) as exc:
        reject("syntax", f"cannot parse the program: {exc}")
    _check_size(tree, limits)
    for node in ast.walk(tree):  # imports anywhere are 'forbidden', whatever the layout
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            reject("forbidden", NODE_HINTS["Import"], node)
    num_stages, stages = _check_structure(tree, limits)
    params = {}
    for index, fn in stages.items():
        params[fn.name] = (fn.args.args[0].arg, fn.args.args[1].arg)
        _FunctionChecker(fn, index, limits).run()
    tree = _normalize(tree)
    names = tuple(stages[i].name for i in range(1, num_stages + 1))
    return CheckedProgram(source, tree, num_stages, names, params)


def _check_size(tree: ast.AST, limits: StaticLimits) -> None:
    count = 0
    stack = [(tree, 0)]
    while stack:  # iterative: a left-deep `1+1+...` chain must not overflow our own stack
        node, depth = stack.pop()
        count += 1
        if count > limits.max_nodes:
            reject("resource", f"program has more than {limits.max_nodes} syntax nodes.", node)
        if depth > limits.max_depth:
            reject("resource", f"expression nesting deeper than {limits.max_depth} levels; "
                   "split it into named intermediate variables.", node)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


def _is_docstring(stmt: ast.stmt) -> bool:
    return (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)
            and isinstance(stmt.value.value, str))


def _check_structure(tree: ast.Module, limits: StaticLimits):
    num_stages = None
    num_node = None
    stages: dict[int, ast.FunctionDef] = {}
    for i, stmt in enumerate(tree.body):
        if i == 0 and _is_docstring(stmt):
            continue
        if isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 \
                and isinstance(stmt.targets[0], ast.Name) and stmt.targets[0].id == "num_stages":
            if num_stages is not None:
                reject("structure", "num_stages is assigned twice.", stmt)
            value = stmt.value
            if not (isinstance(value, ast.Constant) and type(value.value) is int):
                reject("structure", "num_stages must be an integer literal, e.g. "
                       "`num_stages = 2`.", stmt)
            if not 1 <= value.value <= limits.max_stages:
                reject("structure", f"num_stages = {value.value} is outside 1..{limits.max_stages}.",
                       stmt)
            num_stages, num_node = value.value, stmt
            continue
        if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef)):
            match = STAGE_RE.match(stmt.name)
            if match is None:
                reject("structure", f"function {stmt.name!r} is not a stage function; only "
                       "stageN_guidance(keypoints, action_sequence) functions are allowed and "
                       "each must be self-contained (copy shared code into every stage).", stmt)
            index = int(match.group(1))
            if index in stages:
                reject("structure", f"{stmt.name} is defined twice.", stmt)
            _check_signature(stmt, index)
            stages[index] = stmt
            continue
        reject("structure", "the top level may hold only `num_stages = N` and the "
               f"stageN_guidance functions, not a {type(stmt).__name__} statement.", stmt)
    if num_stages is None:
        reject("structure", "missing `num_stages = N` at the top level.", line=1, col=1)
    for index in range(1, num_stages + 1):
        if index not in stages:
            reject("structure", f"num_stages = {num_stages} but stage{index}_guidance is not "
                   "defined; define one function per stage.", num_node)
    for index, fn in stages.items():
        if index > num_stages:
            reject("structure", f"{fn.name} is defined but num_stages = {num_stages}.", fn)
    return num_stages, stages


def _check_signature(fn: ast.FunctionDef | ast.AsyncFunctionDef, index: int) -> None:
    bad = f"must be `def {fn.name}(keypoints, action_sequence):`"
    if isinstance(fn, ast.AsyncFunctionDef):
        reject("structure", f"{fn.name} is async; it {bad}", fn, stage=index)
    a = fn.args
    if fn.decorator_list:
        reject("structure", f"{fn.name} has a decorator; it {bad}", fn.decorator_list[0],
               stage=index)
    if a.vararg or a.kwarg or a.kwonlyargs or a.posonlyargs or a.defaults or a.kw_defaults:
        reject("structure", f"{fn.name} has extra or default parameters; it {bad}", fn,
               stage=index)
    if len(a.args) != 2:
        reject("structure", f"{fn.name} takes {len(a.args)} parameters; it {bad}", fn,
               stage=index)
    if fn.returns is not None or any(arg.annotation is not None for arg in a.args):
        reject("structure", f"{fn.name} has annotations; it {bad}", fn, stage=index)
    if a.args[0].arg == a.args[1].arg:
        reject("structure", f"{fn.name} repeats a parameter name", fn, stage=index)
    for arg in a.args:
        if arg.arg in BUILTINS or arg.arg == "torch" or arg.arg.startswith("__"):
            reject("structure", f"{fn.name}: parameter {arg.arg!r} would hide "
                   f"{'torch' if arg.arg == 'torch' else 'a builtin'}; it {bad}", arg,
                   stage=index)
    if not any(isinstance(n, ast.Return) and n.value is not None for n in ast.walk(fn)):
        reject("structure", f"{fn.name} never returns a value; end it with "
               "`return reward.mean()`.", fn, stage=index)


def _torch_path(node: ast.AST) -> str | None:
    """'linalg.norm' for the expression torch.linalg.norm, else None."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name) and node.id == "torch" and parts:
        return ".".join(reversed(parts))
    return None


class _FunctionChecker:
    """Walks one stage function and rejects anything outside the allowlists."""

    def __init__(self, fn: ast.FunctionDef, stage: int, limits: StaticLimits):
        self.fn = fn
        self.stage = stage
        self.limits = limits
        self.params = {a.arg for a in fn.args.args}
        self.locals = _function_locals(fn)
        self.scopes: list[set[str]] = []  # variables of the comprehensions being visited

    def fail(self, reason: str, message: str, node: ast.AST):
        reject(reason, f"{self.fn.name}: {message}", node, stage=self.stage)

    def run(self) -> None:
        for i, stmt in enumerate(self.fn.body):
            if i == 0 and _is_docstring(stmt):
                continue
            self.visit(stmt)

    def visit(self, node: ast.AST) -> None:
        if not isinstance(node, ALLOWED_NODES):
            kind = type(node).__name__
            self.fail("forbidden", NODE_HINTS.get(kind, f"{kind} is not allowed"), node)
        method = getattr(self, "visit_" + type(node).__name__, None)
        if method is not None:
            method(node)
        else:
            for child in ast.iter_child_nodes(node):
                self.visit(child)

    # statements ----------------------------------------------------------------------------
    def visit_Expr(self, node: ast.Expr) -> None:
        self.visit(node.value)  # a forbidden call inside is the more useful message
        self.fail("forbidden", "expression statements have no effect in a reward function; "
                  "assign the value to a variable or return it.", node)

    def visit_Assign(self, node: ast.Assign) -> None:
        for target in node.targets:
            self._check_target(target)
        self.visit(node.value)

    def visit_AugAssign(self, node: ast.AugAssign) -> None:
        self._check_target(node.target, augmented=True)
        self.visit(node.op)
        self.visit(node.value)

    def visit_For(self, node: ast.For) -> None:
        self._check_target(node.target)
        self.visit(node.iter)
        if node.orelse:
            self.fail("forbidden", "`for ... else` is not allowed.", node.orelse[0])
        for stmt in node.body:
            self.visit(stmt)

    def visit_ListComp(self, node: ast.ListComp) -> None:
        """Python's scoping: the first iterable is read outside the comprehension, every
        target is local to it, and the element sees all of them."""
        scope: set[str] = set()
        for i, gen in enumerate(node.generators):
            if gen.is_async:
                self.fail("forbidden", "async comprehensions are not allowed.", gen.target)
            if i:
                self.scopes.append(scope)
            self.visit(gen.iter)
            if i:
                self.scopes.pop()
            self._check_target(gen.target)
            scope |= _stored_names(gen.target)
            self.scopes.append(scope)
            for cond in gen.ifs:
                self.visit(cond)
            self.scopes.pop()
        self.scopes.append(scope)
        self.visit(node.elt)
        self.scopes.pop()

    def _check_target(self, target: ast.AST, augmented: bool = False) -> None:
        if isinstance(target, ast.Name):
            self._check_identifier(target.id, target)
            if target.id in BUILTINS or target.id == "torch":
                self.fail("forbidden", f"{target.id!r} cannot be rebound: it names "
                          f"{'the torch module' if target.id == 'torch' else 'a builtin'}; "
                          "pick another variable name.", target)
            return
        if isinstance(target, (ast.Tuple, ast.List)) and not augmented:
            for elt in target.elts:
                self._check_target(elt)
            return
        if isinstance(target, ast.Subscript):
            self.fail("forbidden", "assigning to an element (x[i] = ...) modifies a tensor in "
                      "place; build a new tensor with torch.where, torch.cat or torch.stack.",
                      target)
        if isinstance(target, ast.Attribute):
            self.fail("forbidden", "assigning to an attribute is not allowed.", target)
        self.fail("forbidden", f"cannot assign to a {type(target).__name__}.", target)

    # expressions ---------------------------------------------------------------------------
    def _check_identifier(self, name: str, node: ast.AST) -> None:
        if name.startswith("__"):
            self.fail("forbidden", f"name {name!r} is not allowed (double underscore).", node)

    def visit_Name(self, node: ast.Name) -> None:
        name = node.id
        self._check_identifier(name, node)
        if isinstance(node.ctx, ast.Store):
            return
        if name == "torch":
            self.fail("forbidden", "`torch` may only be used as torch.<function>, e.g. "
                      "torch.norm(x, dim=-1); it cannot be stored or passed around.", node)
        if name in self.params or name in self.locals or name in BUILTINS \
                or any(name in scope for scope in self.scopes):
            return
        self.fail("forbidden", f"name {name!r} is not available; a stage may use its two "
                  "parameters, its own local variables, torch.<function> and the builtins "
                  f"{', '.join(sorted(BUILTINS))}.", node)

    def visit_Attribute(self, node: ast.Attribute) -> None:
        path = _torch_path(node)
        if path is not None:
            if any(part.startswith("_") for part in path.split(".")):
                self.fail("forbidden", f"torch.{path}: underscore attributes are not allowed.",
                          node)
            if path not in TORCH_PATHS:
                self.fail("forbidden", f"torch.{path} is not on the allowlist of tensor "
                          "functions (no file, network, global-state or compiler entry "
                          "points).", node)
            return
        attr = node.attr
        if attr.startswith("_"):
            self.fail("forbidden", f"attribute {attr!r} is not allowed (underscore "
                      "attributes reach interpreter internals).", node)
        if attr.endswith("_"):
            self.fail("forbidden", f".{attr}() works in place; use the out-of-place "
                      f".{attr.rstrip('_')}() and assign the result.", node)
        if attr in LEAVES_GRAPH:
            self.fail("forbidden", f".{attr} {LEAVES_GRAPH[attr]}; keep the reward a tensor "
                      "expression.", node)
        if attr not in TENSOR_ATTRS:
            self.fail("forbidden", f"attribute .{attr} is not on the allowlist of tensor "
                      "methods and properties.", node)
        self.visit(node.value)

    def visit_Call(self, node: ast.Call) -> None:
        func = node.func
        if isinstance(func, ast.Name):
            if func.id not in BUILTINS:
                hint = ("stages cannot call helper or other stage functions"
                        if func.id in self.locals or STAGE_RE.match(func.id) else
                        f"callable builtins are {', '.join(sorted(BUILTINS))}")
                self.fail("forbidden", f"call of {func.id!r} is not allowed; {hint}.", func)
        elif not isinstance(func, ast.Attribute):
            self.fail("forbidden", "only torch functions, tensor methods and allowed builtins "
                      "may be called.", func)
        self.visit(func)
        path = _torch_path(func)
        limit = POSITIONAL_LIMITS.get(path)
        if limit is not None and len(node.args) > limit:
            self.fail("forbidden", f"torch.{path} takes at most {limit} positional arguments "
                      "here (a later one would be out= or inplace=); pass options by "
                      "keyword.", node.args[limit])
        if isinstance(func, ast.Attribute) and path is None and func.attr in DTYPE_OR_DEVICE_ONLY:
            for arg in node.args:
                self._check_dtype_or_device(arg)
        if isinstance(func, ast.Attribute) and path is None and func.attr == "new_tensor" \
                and not (node.args and _is_number_literal(node.args[0])):
            self.fail("contract", f".new_tensor() of anything but number literals "
                      f"{LAUNDERING}.", node)
        is_einsum = path == "einsum"
        for i, arg in enumerate(node.args):
            if is_einsum and i == 0 and isinstance(arg, ast.Constant) \
                    and isinstance(arg.value, str):
                if not EINSUM_RE.match(arg.value):
                    self.fail("forbidden", "torch.einsum equation may hold only letters, ',', "
                              "'->', '.' and spaces.", arg)
                continue
            self.visit(arg)
        for kw in node.keywords:
            if kw.arg is None:
                self.fail("forbidden", "`**kwargs` in calls is not allowed.", kw.value)
            if kw.arg == "out":
                self.fail("forbidden", "`out=` writes into an existing tensor; assign the "
                          "result instead.", kw.value)
            if kw.arg not in KWARGS:
                self.fail("forbidden", f"keyword argument {kw.arg}= is not on the allowlist.",
                          kw.value)
            if kw.arg == "device":
                self._check_dtype_or_device(kw.value)
            self.visit(kw.value)

    def _check_dtype_or_device(self, node: ast.AST) -> None:
        """A device or dtype argument: ``x.device``, ``x.dtype`` or ``torch.<dtype>``."""
        if isinstance(node, ast.Attribute) and (node.attr in ("device", "dtype")
                                                or _torch_path(node) is not None):
            return
        self.fail("forbidden", "a device or dtype must be written as x.device, x.dtype or "
                  "torch.float32 (a number or a string would pick a device, e.g. device=0 "
                  "is cuda:0): use .to(dtype=x.dtype, device=x.device).", node)

    def visit_Constant(self, node: ast.Constant) -> None:
        value = node.value
        if isinstance(value, (str, bytes)):
            self.fail("forbidden", "string constants are not allowed in stage functions "
                      "(except the docstring and a torch.einsum equation).", node)
        if isinstance(value, complex):
            self.fail("forbidden", "complex numbers are not allowed.", node)
        if type(value) is int and abs(value) > self.limits.max_int:
            self.fail("resource", f"integer literal {_short(node)} exceeds "
                      f"{self.limits.max_int}.", node)

    def visit_BinOp(self, node: ast.BinOp) -> None:
        if isinstance(node.op, ast.Pow) and isinstance(node.right, ast.Constant) \
                and isinstance(node.right.value, (int, float)) and abs(node.right.value) > 64:
            self.fail("resource", f"exponent {_short(node.right)} is too large (limit 64).", node)
        if _fold_int(node, self.limits.max_int) is _TOO_BIG:
            self.fail("resource", f"integer constant expression {_short(node)} exceeds "
                      f"{self.limits.max_int}.", node)
        self.generic(node)

    def generic(self, node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            self.visit(child)


_TOO_BIG = object()  # _fold_int's marker for a value past the limit


def _fold_int(node: ast.AST, limit: int):
    """The value of an integer-literal expression (+ - * ** //, unary -), None when it is not
    one, or ``_TOO_BIG`` as soon as any partial value exceeds ``limit`` (so folding never
    builds a huge integer: ``limit`` is at most a few hundred bits)."""
    if isinstance(node, ast.Constant):
        if type(node.value) is not int:
            return None
        return _TOO_BIG if abs(node.value) > limit else node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        inner = _fold_int(node.operand, limit)
        return inner if inner is None or inner is _TOO_BIG else -inner
    if not isinstance(node, ast.BinOp):
        return None
    left, right = _fold_int(node.left, limit), _fold_int(node.right, limit)
    if left is _TOO_BIG or right is _TOO_BIG:
        return _TOO_BIG
    if left is None or right is None:
        return None
    if isinstance(node.op, ast.Add):
        value = left + right
    elif isinstance(node.op, ast.Sub):
        value = left - right
    elif isinstance(node.op, ast.Mult):
        value = left * right
    elif isinstance(node.op, ast.FloorDiv):
        value = left // right if right else None
    elif isinstance(node.op, ast.Pow):
        if right < 0 or right > 64:
            return None  # an exponent > 64 is rejected on its own
        if abs(left) > 1 and right * (abs(left).bit_length() - 1) > limit.bit_length():
            return _TOO_BIG
        value = left ** right
    else:
        return None
    if value is not None and abs(value) > limit:
        return _TOO_BIG
    return value


def _short(node: ast.AST, width: int = 60) -> str:
    """Source text of a node for a message, cut to ``width`` characters."""
    try:
        text = ast.unparse(node)
    except (ValueError, RecursionError):  # a 4300-digit literal cannot be printed
        text = "<literal>"
    return text if len(text) <= width else text[: width - 3] + "..."


def _is_number_literal(node: ast.AST) -> bool:
    """A number, or a (nested) list/tuple of numbers, written out in the source."""
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        node = node.operand
    if isinstance(node, ast.Constant):
        return isinstance(node.value, (int, float, bool))
    return isinstance(node, (ast.List, ast.Tuple)) and all(map(_is_number_literal, node.elts))


def _stored_names(target: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}


def _function_locals(fn: ast.FunctionDef) -> set[str]:
    """Names a stage function binds in its own scope (comprehension targets excluded)."""
    names: set[str] = set()
    stack = list(fn.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.ListComp):
            stack.append(node.generators[0].iter)  # only this part is evaluated outside
            continue
        if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            names.add(node.id)
        stack.extend(ast.iter_child_nodes(node))
    return names


class _AugAssignRewriter(ast.NodeTransformer):
    def visit_AugAssign(self, node: ast.AugAssign) -> ast.Assign:
        load = ast.copy_location(ast.Name(id=node.target.id, ctx=ast.Load()), node.target)
        value = ast.copy_location(ast.BinOp(left=load, op=node.op, right=node.value), node)
        return ast.copy_location(ast.Assign(targets=[node.target], value=value), node)


def _normalize(tree: ast.Module) -> ast.Module:
    tree = _AugAssignRewriter().visit(tree)
    return ast.fix_missing_locations(tree)


def compile_checked(checked: CheckedProgram, torch_module) -> dict:
    """Execute the checked module's top level (only ``num_stages`` and ``def``s) and return
    its namespace. Call this only inside the sandbox worker, or with ``trust=True``."""
    code = compile(checked.tree, PROGRAM_FILENAME, "exec", dont_inherit=True)
    namespace = {"__builtins__": safe_builtins(), "torch": program_torch(torch_module)}
    exec(code, namespace)  # noqa: S102 - the tree passed the static gate above
    return namespace


def safe_builtins() -> dict:
    import builtins
    return {name: getattr(builtins, name) for name in BUILTINS}


def program_torch(torch_module):
    """The ``torch`` a program sees: a namespace holding only ``TORCH_PATHS``, with
    ``tensor``/``as_tensor`` refusing tensor data (see ``_literal_only``)."""
    from types import SimpleNamespace

    root = SimpleNamespace()
    for path in sorted(TORCH_PATHS):
        value, holder, parts = torch_module, root, path.split(".")
        try:
            for part in parts:
                value = getattr(value, part)
        except AttributeError:
            continue  # not in this torch version
        for part in parts[:-1]:
            if not hasattr(holder, part):
                setattr(holder, part, SimpleNamespace())
            holder = getattr(holder, part)
        if path in ("tensor", "as_tensor"):
            value = _literal_only(value, path, torch_module.Tensor)
        setattr(holder, parts[-1], value)
    return root


def _literal_only(factory, name: str, tensor_type):
    def guarded(data, *args, **kwargs):
        stack = [data]
        while stack:
            item = stack.pop()
            if isinstance(item, tensor_type):
                raise ProgramRejected("contract", f"torch.{name}() of a tensor value "
                                      f"{LAUNDERING}.")
            if isinstance(item, (list, tuple)):
                stack.extend(item)
        return factory(data, *args, **kwargs)

    guarded.__name__ = name
    return guarded

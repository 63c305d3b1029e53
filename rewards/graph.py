"""Layer 3 of the sandbox: a plain-data description of a traced stage and its replay.

The worker traces each stage with ``make_fx`` into ATen operations, checks every operation
against ``ATEN_OPS`` and writes the graph as JSON-compatible data (never pickle, TorchScript or
``torch.export`` files, which can themselves carry code). The parent rebuilds it with
``ReplayGraph.from_dict``, which resolves every op name through this module's own table and
validates every reference, constant, argument type and recorded shape before anything runs;
it then replays the graph with ordinary autograd.

Description format (``FORMAT``)::

    {"format": "vls-reward-graph/1",
     "float_dtype": "float32",                      # the dtype the trace ran in
     "inputs": [{"name": "keypoints", "shape": [K, 3]}, {"name": "traj", "shape": [2, T, 3]}],
     "particle": {"batch": 2, "scale": 1.0},        # see "Per-particle semantics"
     "constants": {"c0": {"dtype": "int64", "shape": [1], "data": [0]}},
     "nodes": [{"name": "n0", "op": "aten.index.Tensor", "args": [{"ref": "keypoints"},
                [{"ref": "c0"}]], "kwargs": {}, "shape": [1, 3]}, ...],
     "output": "n12"}

Argument encoding: numbers, booleans, null and lists as themselves; a tensor produced earlier as
``{"ref": name}``; ``{"float": "inf" | "-inf" | "nan"}``; ``{"dtype": name}``,
``{"device": "cpu"}``, ``{"layout": "strided"}``, ``{"memory_format": name}``,
``{"str": word}`` (short lowercase option words such as a rounding mode).

Per-particle semantics. A stage is traced on a batch holding ONE particle's trajectory twice,
traj (2, T, 3) = [x_b, x_b] (``"particle": {"batch": 2, "scale": s}``), so the graph computes
r_b = s * R_s(P, [x_b, x_b]): for a program in the paper's format, which returns the mean over
the batch of independent per-particle terms g, that is exactly g(x_b) (s = 1; s = 1/2 for a
program returning the sum). A batch of two rather than one keeps batch-shaped code such as a
bare ``.squeeze()`` working. ``per_particle`` evaluates it for all B particles at once with
``torch.func.vmap`` over the particle dimension, giving (B,) values whose gradient w.r.t.
traj[b] is exactly dg/dx_b (the two copies' gradients add up). The worker verifies that the
program's value on a whole batch is the mean (or sum) of these, so a program that mixes
particles is rejected instead of being silently reinterpreted.

Static shapes and cost. ``from_dict`` first runs the whole graph on the ``meta`` device (shapes
only, nothing allocated or computed): every output shape must be a function of the input
shapes alone and equal the recorded one, so an op whose size depends on data (a boolean mask,
``repeat_interleave`` by a tensor) is refused before anything runs, and the replay can never
allocate more than it declared. The same pass measures ``GraphCost``: elements created and
work (FLOPs of matrix products and distance matrices plus every element read or written), per
particle, bounded by ``GraphLimits``. It also bounds the values of integer tensors
(``rewards.intervals``): an index fed to ``gather``, ``index_select`` or ``index`` must
provably lie inside its dimension for every input, so no trajectory can make the replay raise
(on CUDA: a device-side assert that poisons the process's context).

Dtype and device. Tensors that the trace created in ``float_dtype`` (constants, factory calls,
``.float()``) are created in the floating dtype of the inputs at replay, and every device
argument becomes the inputs' device, so a graph traced on CPU in float32 runs on any device in
float32 or float64.
"""

from __future__ import annotations

import logging
import math
import operator
import re
import threading
from dataclasses import dataclass

import torch

from rewards.errors import ProgramRejected

logger = logging.getLogger(__name__)

FORMAT = "vls-reward-graph/1"
MAX_BATCHED_GRAPHS = 8  # cached batched graphs per stage (one per batch size, dtype, device)
# Tracing a batched graph costs milliseconds per op once; above this many ops vmap runs instead.
MAX_BATCHED_NODES = 200
_TRACE_LOCK = threading.Lock()

# ATen operator packets a reward graph may contain (any overload except out= variants).
# Pure tensor math only: no in-place ops (trailing "_"), no random sampling, no copy_/set_,
# no _local_scalar_dense (data-dependent Python values), nothing that allocates uninitialised
# memory or reaches storage.
ATEN_OPS = frozenset("""
add sub rsub mul div neg pow abs sqrt rsqrt exp exp2 log log2 log10 log1p expm1 sin cos tan
sinh cosh tanh asin acos atan asinh acosh atanh atan2 sigmoid reciprocal sign sgn floor ceil
round trunc frac remainder fmod hypot lerp erf clamp clamp_min clamp_max minimum maximum fmin
fmax where relu softplus heaviside xlogy addcmul nan_to_num square masked_fill
sum mean prod amax amin max min argmax argmin logsumexp cumsum cumprod var std var_mean
std_mean linalg_vector_norm norm median topk sort all any
_softmax _log_softmax
gt lt ge le eq ne logical_and logical_or logical_not logical_xor bitwise_and bitwise_or
bitwise_xor bitwise_not isnan isinf isfinite
view _unsafe_view reshape unsqueeze squeeze permute transpose t expand select slice index
index_select gather cat stack split split_with_sizes unbind flip roll repeat repeat_interleave
diagonal diag diag_embed tril triu clone alias detach lift_fresh_copy _to_copy
arange full zeros ones zeros_like ones_like full_like scalar_tensor eye linspace new_zeros
new_ones new_full
mm bmm addmm dot mv linalg_cross cross _cdist_forward _euclidean_dist
mse_loss smooth_l1_loss huber_loss
""".split())

DTYPES = {
    "float32": torch.float32, "float64": torch.float64, "float16": torch.float16,
    "bfloat16": torch.bfloat16, "int64": torch.int64, "int32": torch.int32,
    "int16": torch.int16, "int8": torch.int8, "uint8": torch.uint8, "bool": torch.bool,
}
DTYPE_NAMES = {v: k for k, v in DTYPES.items()}
# Overloads whose output size depends on tensor data (refused even before the meta check).
DATA_DEPENDENT_OVERLOADS = frozenset({
    "aten.repeat_interleave.Tensor", "aten.repeat_interleave.self_Tensor",
})
# Ops whose work is not linear in their inputs and outputs: packet -> (the argument whose last
# dimension is contracted, FLOPs per output element and per contracted index).
PRODUCT_OPS = {"mm": (0, 2), "bmm": (0, 2), "mv": (0, 2), "dot": (0, 2), "addmm": (1, 2),
               "_cdist_forward": (0, 3), "_euclidean_dist": (0, 3)}
MEMORY_FORMATS = {
    "contiguous_format": torch.contiguous_format, "preserve_format": torch.preserve_format,
}
MEMORY_FORMAT_NAMES = {v: k for k, v in MEMORY_FORMATS.items()}
WORD_RE = re.compile(r"^[a-z_]{1,24}$")
NODE_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")


class GraphError(ValueError):
    """A graph description is malformed or uses something outside the op table."""


class GraphTooLarge(GraphError):
    """A graph exceeds GraphLimits (too many ops or constant elements, too large a tensor,
    too much work) or makes a tensor whose size depends on data (so it has no bound)."""


class IndexOutOfRange(GraphError):
    """An index tensor is not provably inside the dimension it indexes."""


@dataclass(frozen=True)
class GraphLimits:
    """Bounds on a graph description (checked before replay), per particle.

    max_node_elements: any single tensor; max_total_elements: all tensors the graph creates
    together (bounds the memory of a replay: at batch B the forward pass creates at most
    B * max_total_elements elements); max_work: FLOP-equivalents (see ``GraphCost``);
    max_nodes: operations (bounds the per-call dispatch overhead); max_constant_elements:
    the constants shipped with the graph.
    """

    max_nodes: int = 1_000
    max_constant_elements: int = 100_000
    max_node_elements: int = 100_000
    max_total_elements: int = 250_000
    max_work: int = 2_000_000

    def __post_init__(self):
        for name in ("max_nodes", "max_constant_elements", "max_node_elements",
                     "max_total_elements", "max_work"):
            if getattr(self, name) < 1:
                raise ValueError(f"GraphLimits.{name} must be >= 1")


@dataclass(frozen=True)
class GraphCost:
    """What one particle's replay creates and computes, measured on the meta device.

    elements: tensor elements of every node output and constant; work: FLOPs of matrix
    products and distance matrices plus every element each op reads and writes.
    """

    nodes: int
    elements: int
    work: int


def graph_rejection(exc: GraphError, stage: int, name: str) -> ProgramRejected:
    """The rejection for a stage whose graph failed validation: ``resource`` (size, work, or
    a size that depends on data), ``contract`` (an index not provably in range) or
    ``forbidden`` (an op or argument outside the table)."""
    if isinstance(exc, GraphTooLarge):
        return ProgramRejected("resource", f"{name}: {exc}", stage=stage)
    if isinstance(exc, IndexOutOfRange):
        return ProgramRejected("contract", f"{name}: {exc}", stage=stage)
    return ProgramRejected("forbidden", f"{name}: {exc}", stage=stage)


def op_name(target) -> str:
    """'aten.mul.Tensor' for torch.ops.aten.mul.Tensor; 'getitem' for operator.getitem."""
    if target is operator.getitem:
        return "getitem"
    if isinstance(target, torch._ops.OpOverload):
        return f"{target.namespace}.{target._opname}.{target._overloadname}"
    return repr(target)


def resolve_op(name: str):
    """The callable for an allowed op name from this module's own table, else GraphError."""
    if name == "getitem":
        return operator.getitem
    parts = name.split(".")
    if len(parts) != 3 or parts[0] != "aten":
        raise GraphError(f"op {name!r} is not an ATen op of the form aten.<op>.<overload>")
    _, packet, overload = parts
    if packet not in ATEN_OPS:
        raise GraphError(f"op {name!r} is not on the reward-graph allowlist")
    if overload.endswith("out") or "_out" in overload:
        raise GraphError(f"op {name!r}: out= overloads are not allowed")
    if name in DATA_DEPENDENT_OVERLOADS:
        raise GraphTooLarge(f"op {name!r} makes a tensor whose size depends on data (repeat "
                            "counts from a tensor); use a fixed int or torch.where")
    try:
        return getattr(getattr(torch.ops.aten, packet), overload)
    except AttributeError as exc:
        raise GraphError(f"op {name!r} does not exist in this torch {torch.__version__}") from exc


# -------------------------------------------------------------------------------------------
# Tracing side (worker): fx GraphModule -> description

# Ops whose output aliases an input: a tensor seen through one of these is not "fresh".
VIEW_OPS = frozenset("""
view _unsafe_view reshape unsqueeze squeeze permute transpose t expand select slice alias
detach diagonal unbind split split_with_sizes as_strided real imag view_as
""".split())


def remove_internal_mutations(gm: torch.fx.GraphModule) -> torch.fx.GraphModule:
    """Rewrite in-place ops on fresh temporaries into their out-of-place forms.

    Some composite ops decompose into in-place updates of temporaries they created
    (``cosine_similarity`` clamps a cloned norm with ``clamp_min_``). For a node
    ``y = op_(x, ...)`` where ``x`` was produced by a non-view op of this graph and no view of
    ``x`` exists, the node becomes ``y = op(x, ...)`` and every later reader of ``x`` reads
    ``y`` instead, which is exactly what the mutation meant. Anything else (mutating an input,
    a constant or a view) raises GraphError.
    """
    graph = gm.graph
    order = {node: i for i, node in enumerate(graph.nodes)}
    for node in list(graph.nodes):
        if node.op != "call_function" or not isinstance(node.target, torch._ops.OpOverload):
            continue
        packet = node.target._opname
        if not packet.endswith("_") or packet.startswith("_"):
            continue
        base = packet[:-1]
        name = op_name(node.target)
        if base not in ATEN_OPS or base in VIEW_OPS:
            raise GraphError(f"in-place op {name} is not allowed")
        try:
            functional = getattr(getattr(torch.ops.aten, base), node.target._overloadname)
        except AttributeError as exc:
            raise GraphError(f"in-place op {name} has no out-of-place form") from exc
        mutated = node.args[0] if node.args else None
        if not isinstance(mutated, torch.fx.Node) or mutated.op != "call_function" \
                or not isinstance(mutated.target, torch._ops.OpOverload) \
                or mutated.target._opname in VIEW_OPS:
            raise GraphError(f"in-place op {name} modifies an input, a constant or a view")
        if any(isinstance(u.target, torch._ops.OpOverload) and u.target._opname in VIEW_OPS
               for u in mutated.users):
            raise GraphError(f"in-place op {name} modifies a tensor that has views")
        with graph.inserting_before(node):
            replacement = graph.call_function(functional, node.args, node.kwargs)
        replacement.meta = dict(node.meta)
        order[replacement] = order[node]
        node.replace_all_uses_with(replacement)
        for user in list(mutated.users):
            if user is not replacement and order.get(user, -1) > order[node]:
                user.replace_input_with(mutated, replacement)
        graph.erase_node(node)
    graph.lint()
    gm.recompile()
    return gm



INPUT_NAMES = ("keypoints", "traj")


def trace_stage(fn, keypoints: torch.Tensor, traj: torch.Tensor,
                limits: GraphLimits | None = None, scale: float = 1.0) -> dict:
    """Trace ``fn(keypoints (K,3), traj (n,T,3))`` into ATen ops and describe it; ``traj``
    is one particle repeated n times and ``scale`` turns the output into its own reward.

    Exceptions raised by ``fn`` propagate unchanged (the caller classifies them); the
    data-dependent-value error of make_fx (float()/if on a tensor) is a RuntimeError whose
    message names ``_local_scalar_dense``.
    """
    from torch.fx.experimental.proxy_tensor import make_fx

    gm = make_fx(fn, tracing_mode="real")(keypoints, traj)
    remove_internal_mutations(gm)
    description = describe_graph(gm, INPUT_NAMES, limits)
    description["particle"] = {"batch": int(traj.shape[0]), "scale": float(scale)}
    return description


def describe_graph(gm: torch.fx.GraphModule, input_names: tuple[str, str] = INPUT_NAMES,
                   limits: GraphLimits | None = None) -> dict:
    """Serialize a make_fx GraphModule into the plain-data description.

    Raises GraphError for ops outside ATEN_OPS or argument types outside the encoding.
    """
    limits = limits or GraphLimits()
    names: dict[str, str] = {}
    inputs, constants, nodes = [], {}, []
    output = None
    float_dtype = None
    n_const = 0
    for node in gm.graph.nodes:
        if node.op == "placeholder":
            if len(inputs) >= 2:
                raise GraphError("a stage graph must have exactly two inputs")
            name = input_names[len(inputs)]
            names[node.name] = name
            val = node.meta.get("val")
            inputs.append({"name": name, "shape": list(val.shape)})
            if val.is_floating_point():
                float_dtype = val.dtype
        elif node.op == "get_attr":
            value = getattr(gm, node.target)
            if not isinstance(value, torch.Tensor):
                raise GraphError(f"constant {node.target!r} is not a tensor")
            value = value.detach().cpu()
            if value.dtype not in DTYPE_NAMES:
                raise GraphError(f"constant of dtype {value.dtype} is not supported")
            n_const += value.numel()
            if n_const > limits.max_constant_elements:
                raise GraphTooLarge(f"constants exceed {limits.max_constant_elements} elements")
            name = f"c{len(constants)}"
            names[node.name] = name
            data = value.reshape(-1).tolist()
            if value.is_floating_point():
                data = [_encode_float(x) for x in data]
            constants[name] = {"dtype": DTYPE_NAMES[value.dtype], "shape": list(value.shape),
                               "data": data}
        elif node.op == "call_function":
            op = op_name(node.target)
            resolve_op(op)
            name = f"n{len(nodes)}"
            names[node.name] = name
            entry = {"name": name, "op": op, "args": _encode(list(node.args), names),
                     "kwargs": {str(k): _encode(v, names) for k, v in node.kwargs.items()}}
            shape = _meta_shape(node)
            if shape is not None:
                flat = shape if not shape or not isinstance(shape[0], list) else max(
                    shape, key=math.prod)
                if math.prod(flat) > limits.max_node_elements:
                    raise GraphTooLarge(f"op {op} makes a tensor of shape {flat}, more than "
                                        f"{limits.max_node_elements} elements")
                entry["shape"] = shape
            nodes.append(entry)
            if len(nodes) > limits.max_nodes:
                raise GraphTooLarge(f"graph has more than {limits.max_nodes} operations")
        elif node.op == "output":
            out = node.args[0]
            if isinstance(out, (list, tuple)):
                if len(out) != 1:
                    raise GraphError("a stage graph must have exactly one output")
                out = out[0]
            if not isinstance(out, torch.fx.Node):
                raise GraphError("the stage output is not a traced tensor")
            output = names[out.name]
        else:
            raise GraphError(f"unsupported graph node kind {node.op!r}")
    if output is None or len(inputs) != 2:
        raise GraphError("graph has no output or not two inputs")
    return {"format": FORMAT, "float_dtype": DTYPE_NAMES[float_dtype or torch.float32],
            "inputs": inputs, "particle": {"batch": inputs[1]["shape"][0], "scale": 1.0},
            "constants": constants, "nodes": nodes, "output": output}


def _encode_float(x: float):
    if math.isfinite(x):
        return x
    return {"float": "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")}


def _meta_shape(node: torch.fx.Node):
    val = node.meta.get("val")
    if isinstance(val, torch.Tensor):
        return list(val.shape)
    if isinstance(val, (list, tuple)) and all(isinstance(v, torch.Tensor) for v in val):
        return [list(v.shape) for v in val]
    return None


def _encode(value, names: dict[str, str]):
    if isinstance(value, torch.fx.Node):
        return {"ref": names[value.name]}
    if value is None or isinstance(value, bool) or isinstance(value, int):
        return value
    if isinstance(value, float):
        return _encode_float(value)
    if isinstance(value, (list, tuple)):
        return [_encode(v, names) for v in value]
    if isinstance(value, torch.dtype):
        if value not in DTYPE_NAMES:
            raise GraphError(f"dtype {value} is not supported")
        return {"dtype": DTYPE_NAMES[value]}
    if isinstance(value, torch.device):
        return {"device": value.type}
    if isinstance(value, torch.layout):
        if value is not torch.strided:
            raise GraphError(f"layout {value} is not supported")
        return {"layout": "strided"}
    if isinstance(value, torch.memory_format):
        if value not in MEMORY_FORMAT_NAMES:
            raise GraphError(f"memory format {value} is not supported")
        return {"memory_format": MEMORY_FORMAT_NAMES[value]}
    if isinstance(value, str) and WORD_RE.match(value):
        return {"str": value}
    raise GraphError(f"op argument of type {type(value).__name__} is not supported")


# -------------------------------------------------------------------------------------------
# Replay side (parent): description -> validated program of resolved ops


@dataclass(frozen=True)
class _Node:
    name: str
    fn: object
    args: tuple
    kwargs: dict
    shape: tuple | None


@dataclass(frozen=True)
class _Ref:
    name: str


@dataclass(frozen=True)
class _Marker:
    kind: str  # "device" or "float_dtype"


_DEVICE = _Marker("device")
_FLOAT = _Marker("float_dtype")


class ReplayGraph:
    """A validated stage graph, run with this process's own ATen ops and ordinary autograd.

    ``__call__(keypoints (K,3), traj (n,T,3)) -> ()`` runs the graph as traced (n = the
    traced batch); ``per_particle(keypoints (K,3), traj (B,T,3)) -> (B,)`` gives each
    particle's own reward.
    """

    def __init__(self, description: dict, nodes, constants, output: str, input_shapes,
                 float_dtype: torch.dtype, particle_batch: int = 1, scale: float = 1.0,
                 cost: GraphCost | None = None):
        self.description = description
        self.cost = cost
        self._nodes = nodes
        self._constants = constants  # name -> (cpu tensor, is traced float dtype)
        self._output = output
        self.input_shapes = input_shapes
        self.float_dtype = float_dtype
        self.particle_batch = particle_batch
        self.scale = scale
        self._cache: dict = {}
        self._batched: dict = {}

    @property
    def num_ops(self) -> int:
        return len(self._nodes)

    def ops(self) -> list[str]:
        return [n["op"] for n in self.description["nodes"]]

    @classmethod
    def from_dict(cls, data: dict, limits: GraphLimits | None = None) -> ReplayGraph:
        """Validate a description and resolve its ops; raise GraphError if anything is off."""
        limits = limits or GraphLimits()
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise GraphError(f"not a {FORMAT} description")
        float_dtype = _dtype(data.get("float_dtype"))
        if not float_dtype.is_floating_point:
            raise GraphError("float_dtype must be a floating dtype")
        inputs = data.get("inputs")
        if not isinstance(inputs, list) or len(inputs) != 2:
            raise GraphError("a stage graph has exactly two inputs")
        known: set[str] = set()
        shapes, input_names = [], []
        for item in inputs:
            name = _name(item.get("name") if isinstance(item, dict) else None)
            shapes.append(_shape(item.get("shape"), limits))
            input_names.append(name)
            known.add(name)
        particle = data.get("particle", {"batch": 1, "scale": 1.0})
        if not isinstance(particle, dict) or set(particle) != {"batch", "scale"}:
            raise GraphError("particle must be {'batch': n, 'scale': s}")
        batch, scale = particle["batch"], particle["scale"]
        if type(batch) is not int or not 1 <= batch <= 8 or len(shapes[1]) != 3 \
                or shapes[1][0] != batch or shapes[1][2] != 3:
            raise GraphError(f"traj input shape {shapes[1]} does not fit a particle batch {batch}")
        if not isinstance(scale, (int, float)) or isinstance(scale, bool) or not 0 < scale <= 1:
            raise GraphError(f"bad particle scale {scale!r}")
        constants = {}
        n_const = 0
        consts = data.get("constants", {})
        if not isinstance(consts, dict):
            raise GraphError("constants must be a mapping")
        for name, spec in consts.items():
            _name(name)
            if name in known:
                raise GraphError(f"duplicate name {name!r}")
            if not isinstance(spec, dict):
                raise GraphError(f"constant {name!r} is malformed")
            dtype = _dtype(spec.get("dtype"))
            shape = _shape(spec.get("shape"), limits)
            numel = math.prod(shape)
            n_const += numel
            if n_const > limits.max_constant_elements:
                raise GraphTooLarge(f"constants exceed {limits.max_constant_elements} elements")
            flat = spec.get("data")
            if not isinstance(flat, list) or len(flat) != numel:
                raise GraphError(f"constant {name!r} has {len(flat) if isinstance(flat, list) else '?'}"
                                 f" values for shape {shape}")
            values = [_number(v) for v in flat]
            tensor = torch.tensor(values, dtype=dtype).reshape(shape)
            constants[name] = (tensor, dtype == float_dtype)
            known.add(name)
        raw_nodes = data.get("nodes")
        if not isinstance(raw_nodes, list) or len(raw_nodes) > limits.max_nodes:
            raise GraphTooLarge(f"nodes must be a list of at most {limits.max_nodes} operations")
        nodes = []
        for item in raw_nodes:
            if not isinstance(item, dict):
                raise GraphError("a node must be a mapping")
            name = _name(item.get("name"))
            if name in known:
                raise GraphError(f"duplicate name {name!r}")
            fn = resolve_op(str(item.get("op")))
            raw_args, raw_kwargs = item.get("args", []), item.get("kwargs", {})
            if not isinstance(raw_args, list) or not isinstance(raw_kwargs, dict):
                raise GraphError(f"node {name!r}: args must be a list and kwargs a mapping")
            args = _decode(raw_args, known, float_dtype)
            kwargs = {}
            for key, raw in raw_kwargs.items():
                if not isinstance(key, str) or not WORD_RE.match(key):
                    raise GraphError(f"node {name!r}: bad keyword {key!r}")
                kwargs[key] = _decode(raw, known, float_dtype)
            shape = item.get("shape")
            if not isinstance(shape, list):
                raise GraphError(f"node {name!r} has no recorded output shape")
            if shape and isinstance(shape[0], list):
                shape = tuple(_shape(s, limits) for s in shape)
            else:
                shape = _shape(shape, limits)
            if fn is operator.getitem and not (len(args) == 2 and isinstance(args[0], _Ref)
                                               and type(args[1]) is int):
                raise GraphError(f"node {name!r}: getitem takes (node, int)")
            nodes.append(_Node(name, fn, tuple(args), kwargs, shape))
            known.add(name)
        output = data.get("output")
        if output not in known:
            raise GraphError("graph output refers to an unknown node")
        cost = _check_shapes(nodes, constants, tuple(zip(input_names, shapes, strict=True)),
                             float_dtype, limits)
        return cls(data, tuple(nodes), constants, output, tuple(shapes), float_dtype,
                   batch, float(scale), cost)

    def __call__(self, keypoints: torch.Tensor, traj: torch.Tensor) -> torch.Tensor:
        """Run the graph as traced: keypoints (K,3), traj (n,T,3) -> 0-dim value."""
        dtype = torch.promote_types(keypoints.dtype, traj.dtype)
        if not dtype.is_floating_point:
            raise TypeError(f"keypoints/traj must be floating point, got {dtype}")
        device = traj.device
        env: dict[str, object] = {}
        for (name, shape), value in zip(self._input_items(), (keypoints, traj), strict=True):
            if list(value.shape) != list(shape):
                raise ValueError(f"graph input {name} must have shape {tuple(shape)}, got "
                                 f"{tuple(value.shape)}")
            env[name] = value
        for name, (tensor, is_float) in self._constants.items():
            env[name] = self._constant(name, tensor, is_float, dtype, device)
        context = {"device": device, "float_dtype": dtype}
        for node in self._nodes:
            args = _bind(node.args, env, context)
            kwargs = _bind(node.kwargs, env, context)
            value = node.fn(*args, **kwargs)
            if _shape_of(value) != node.shape:
                raise GraphError(f"node {node.name}: shape {_shape_of(value)} differs from the "
                                 f"traced shape {node.shape}")
            env[node.name] = value
        return env[self._output]

    def per_particle(self, keypoints: torch.Tensor, traj: torch.Tensor) -> torch.Tensor:
        """Rewards of every particle: keypoints (K,3), traj (B,T,3) -> (B,).

        The first call for a (B, dtype, device) traces this graph's own vmap-ed replay once
        into a batched ATen graph (our ops only: no program code is involved) and checks it
        against the vmap result; later calls run that graph, about twice as fast as vmap.
        Inside functorch transforms, for graphs of more than MAX_BATCHED_NODES ops (whose
        one-off trace would take seconds), or where tracing fails, the vmap path runs instead.
        """
        key = (traj.shape[0], keypoints.dtype, traj.dtype, str(traj.device))
        batched = self._batched.get(key)
        if batched is None and self.num_ops <= MAX_BATCHED_NODES and _traceable(keypoints, traj):
            batched = self._build_batched(key, keypoints, traj)
        if batched:
            return batched(keypoints, traj)
        return self.per_particle_vmap(keypoints, traj)

    def per_particle_vmap(self, keypoints: torch.Tensor, traj: torch.Tensor) -> torch.Tensor:
        """The reference per-particle path: ``torch.func.vmap`` over this graph's replay,
        with every traced shape checked. Same result as ``per_particle``, no caching."""
        n, scale = self.particle_batch, self.scale

        def one_particle(kp: torch.Tensor, x: torch.Tensor) -> torch.Tensor:  # x (1,T,3)
            value = self(kp, x.expand(n, -1, -1))
            return value * scale if scale != 1.0 else value

        return torch.func.vmap(one_particle, in_dims=(None, 0))(keypoints, traj.unsqueeze(1))

    def _build_batched(self, key, keypoints: torch.Tensor, traj: torch.Tensor):
        from torch.fx.experimental.proxy_tensor import make_fx

        kp, tr = keypoints.detach(), traj.detach()
        try:
            def replay(keypoints_, traj_):
                return self.per_particle_vmap(keypoints_, traj_)

            with _TRACE_LOCK:
                gm = make_fx(replay)(kp, tr)
            with torch.no_grad():
                ok = torch.allclose(gm(kp, tr), self.per_particle_vmap(kp, tr), rtol=1e-6, atol=1e-7,
                                    equal_nan=True)
        except Exception as exc:  # noqa: BLE001 - fall back to vmap, which is always exact
            logger.debug("batched reward graph unavailable for %s: %s", key, exc)
            ok, gm = False, None
        if len(self._batched) >= MAX_BATCHED_GRAPHS:
            self._batched.pop(next(iter(self._batched)))
        self._batched[key] = gm if ok else False
        return self._batched[key]

    def _input_items(self):
        return [(item["name"], item["shape"]) for item in self.description["inputs"]]

    def _constant(self, name, tensor, is_float, dtype, device):
        key = (name, dtype, str(device))
        value = self._cache.get(key)
        if value is None:
            value = tensor.to(device=device, dtype=dtype if is_float else tensor.dtype)
            self._cache[key] = value
        return value


def _check_shapes(nodes: list[_Node], constants: dict, inputs: tuple, float_dtype: torch.dtype,
                  limits: GraphLimits) -> GraphCost:
    """Run the graph on the meta device: check every recorded shape, measure the cost and
    prove every index in range. Raises GraphError, GraphTooLarge or IndexOutOfRange."""
    from rewards.intervals import IntervalTracker

    meta = torch.device("meta")
    env: dict[str, object] = {name: torch.empty(shape, dtype=float_dtype, device=meta)
                              for name, shape in inputs}
    ranges = IntervalTracker()
    elements = 0
    for name, (tensor, is_float) in constants.items():
        env[name] = torch.empty(tensor.shape, dtype=float_dtype if is_float else tensor.dtype,
                                device=meta)
        ranges.constant(name, tensor)
        elements += tensor.numel()
    context = {"device": meta, "float_dtype": float_dtype}
    work = 0
    for node in nodes:
        args = _bind(node.args, env, context)
        kwargs = _bind(node.kwargs, env, context)
        op = op_name(node.fn)
        try:
            value = node.fn(*args, **kwargs)
        except Exception as exc:  # noqa: BLE001 - any failure means "not shape-static"
            first = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise GraphTooLarge(f"op {op} ({node.name}) cannot be sized from shapes alone "
                                f"({first}): the size of its result would depend on the "
                                "data (a boolean mask, a count taken from a tensor?), so its "
                                "memory has no bound; use torch.where and fixed sizes") from None
        if _shape_of(value) != node.shape:
            raise GraphError(f"node {node.name}: recorded shape {node.shape} differs from the "
                             f"shape its op makes, {_shape_of(value)}")
        outs = [value] if isinstance(value, torch.Tensor) else list(value)
        out_numel = sum(t.numel() for t in outs if isinstance(t, torch.Tensor))
        elements += out_numel
        work += out_numel + sum(t.numel() for t in _tensors(args) + _tensors(kwargs))
        product = None if node.fn is operator.getitem else PRODUCT_OPS.get(node.fn._opname)
        if product is not None:
            operand, flops = product
            work += flops * out_numel * args[operand].shape[-1]
        if elements > limits.max_total_elements:
            raise GraphTooLarge(f"the traced graph's tensors would hold more than "
                                f"{limits.max_total_elements} elements per particle")
        problem = ranges.step(node.name, node.fn, node.args, node.kwargs, args, value)
        if problem:
            raise IndexOutOfRange(f"node {node.name} ({op}): {problem}")
        env[node.name] = value
    if work > limits.max_work:
        raise GraphTooLarge(f"the traced graph would cost about {work:.3g} FLOPs per particle, more "
                            f"than the limit of {limits.max_work:.3g}; a reward needs few "
                            "small operations (no large matrix products)")
    return GraphCost(len(nodes), elements, work)


def _tensors(value) -> list[torch.Tensor]:
    if isinstance(value, torch.Tensor):
        return [value]
    if isinstance(value, (list, tuple)):
        return [t for v in value for t in _tensors(v)]
    if isinstance(value, dict):
        return [t for v in value.values() for t in _tensors(v)]
    return []


def _shape_of(value):
    if isinstance(value, torch.Tensor):
        return tuple(value.shape)
    if isinstance(value, (list, tuple)) and all(isinstance(v, torch.Tensor) for v in value):
        return tuple(tuple(v.shape) for v in value)
    return None


def _traceable(*tensors: torch.Tensor) -> bool:
    """False inside functorch transforms or tracing (wrapped tensors cannot be re-traced)."""
    try:
        from torch._C._functorch import is_functorch_wrapped_tensor
    except ImportError:
        return False
    return not any(is_functorch_wrapped_tensor(t) or type(t) is not torch.Tensor for t in tensors)


def _name(value) -> str:
    if not isinstance(value, str) or not NODE_NAME_RE.match(value):
        raise GraphError(f"bad name {value!r}")
    return value


def _dtype(value) -> torch.dtype:
    if not isinstance(value, str) or value not in DTYPES:
        raise GraphError(f"unknown dtype {value!r}; known: {sorted(DTYPES)}")
    return DTYPES[value]


def _shape(value, limits: GraphLimits) -> tuple[int, ...]:
    if not isinstance(value, list) or len(value) > 8 \
            or not all(type(v) is int and v >= 0 for v in value):
        raise GraphError(f"bad shape {value!r}")
    if math.prod(value) > limits.max_node_elements:
        raise GraphTooLarge(f"shape {value} exceeds {limits.max_node_elements} elements")
    return tuple(value)


def _number(value):
    if isinstance(value, dict):
        if set(value) == {"float"} and value["float"] in ("inf", "-inf", "nan"):
            return float(value["float"])
        raise GraphError(f"bad number {value!r}")
    if value is None or not isinstance(value, (bool, int, float)):
        raise GraphError(f"bad number {value!r}")
    return value


def _decode(value, known: set[str], float_dtype: torch.dtype):
    if value is None or isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, list):
        return [_decode(v, known, float_dtype) for v in value]
    if isinstance(value, dict) and len(value) == 1:
        (key, inner), = value.items()
        if key == "ref":
            if inner not in known:
                raise GraphError(f"reference to unknown or later node {inner!r}")
            return _Ref(inner)
        if key == "float":
            return _number(value)
        if key == "dtype":
            dtype = _dtype(inner)
            return _FLOAT if dtype == float_dtype else dtype
        if key == "device":
            if not isinstance(inner, str) or not WORD_RE.match(inner):
                raise GraphError(f"bad device {inner!r}")
            return _DEVICE
        if key == "layout":
            if inner != "strided":
                raise GraphError(f"layout {inner!r} is not supported")
            return torch.strided
        if key == "memory_format":
            if inner not in MEMORY_FORMATS:
                raise GraphError(f"memory format {inner!r} is not supported")
            return MEMORY_FORMATS[inner]
        if key == "str":
            if not isinstance(inner, str) or not WORD_RE.match(inner):
                raise GraphError(f"bad option word {inner!r}")
            return inner
    raise GraphError(f"bad argument {value!r}")


def _bind(value, env: dict, context: dict):
    if isinstance(value, _Ref):
        return env[value.name]
    if value is _DEVICE:
        return context["device"]
    if value is _FLOAT:
        return context["float_dtype"]
    if isinstance(value, (list, tuple)):
        return [_bind(v, env, context) for v in value]
    if isinstance(value, dict):
        return {k: _bind(v, env, context) for k, v in value.items()}
    return value

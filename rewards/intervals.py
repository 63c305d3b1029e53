"""Value bounds of a reward graph's tensors, to prove every index in range before replay.

``rewards.graph`` walks a stage graph once on the meta device (shapes only) and feeds each
node to ``IntervalTracker.step``. The tracker keeps, per tensor, a closed interval
``(lo, hi)`` that holds every element for every possible input, or ``None`` when nothing is
known (the inputs themselves, and any op without a rule here). The rules are sound
over-approximations (``i.clamp(0, 14)`` lies in [0, 14]; ``argmin`` over a dimension of size
m in [0, m-1]; ``arange``, constants and factories are exact), so when an index fed to
``gather``, ``index_select`` or ``index`` has a known interval inside its dimension, no
trajectory or keypoint set can make the replay raise there. An index whose interval is unknown
or too wide is reported; the program can always fix it with an explicit ``clamp`` of the
integer index.

Two things no interval survives: a float turned into an integer (NaN passes through
``clamp`` and becomes INT64_MIN), and an integer interval that leaves its dtype's range
(the value wraps). Both give an unknown interval.
"""

from __future__ import annotations

import math
import operator

import torch

Interval = tuple[float, float] | None

# Ops whose outputs hold only values of their first input (views, copies, selections).
SAME_VALUES = frozenset("""
view _unsafe_view reshape unsqueeze squeeze permute transpose t expand select slice alias detach
clone lift_fresh_copy flip roll repeat diagonal gather index_select index amax amin unbind split
split_with_sizes
""".split())
BOOLEAN = frozenset("""
gt lt ge le eq ne logical_and logical_or logical_not logical_xor isnan isinf isfinite
""".split())
ARG_INDICES = frozenset({"argmax", "argmin"})
WITH_INDICES = frozenset({"sort", "topk", "max", "min", "median"})  # (values, indices) forms
CONSTANT_FILL = {"zeros": 0, "zeros_like": 0, "new_zeros": 0, "ones": 1, "ones_like": 1,
                 "new_ones": 1}


def _union(*items: Interval) -> Interval:
    if not items or any(i is None for i in items):
        return None
    return (min(i[0] for i in items), max(i[1] for i in items))


def _checked(lo: float, hi: float) -> Interval:
    return None if math.isnan(lo) or math.isnan(hi) else (lo, hi)


def _scaled(a: Interval, b: Interval) -> Interval:
    if a is None or b is None:
        return None
    with_nan = [x * y for x in a for y in b]
    return None if any(math.isnan(v) for v in with_nan) else (min(with_nan), max(with_nan))


def _shift(a: Interval, b: Interval, sign: int) -> Interval:
    if a is None or b is None:
        return None
    return _checked(a[0] + sign * (b[0] if sign > 0 else b[1]),
                    a[1] + sign * (b[1] if sign > 0 else b[0]))


def _clamped(x: Interval, low: Interval, high: Interval) -> Interval:
    """max(min-clamp) then min(max-clamp); a missing bound is (-inf, inf) / left out."""
    lo, hi = x if x is not None else (-math.inf, math.inf)
    if low is not None:
        lo, hi = max(lo, low[0]), max(hi, low[1])
    if high is not None:
        lo, hi = min(lo, high[0]), min(hi, high[1])
    return _checked(lo, hi)


def _fits(known, value):
    """``known`` for integer outputs only when it fits their dtype (else the value wraps)."""
    if isinstance(known, list):
        return [_fits(k, v) for k, v in zip(known, value, strict=True)]
    if known is None or not isinstance(value, torch.Tensor) or value.is_floating_point() \
            or value.dtype == torch.bool:
        return known
    info = torch.iinfo(value.dtype)
    return known if info.min <= known[0] and known[1] <= info.max else None


def _dim_size(t: torch.Tensor, dim) -> int:
    if dim is None:
        return t.numel()
    return t.shape[dim] if t.dim() else 1


class IntervalTracker:
    """Value intervals of named graph tensors; see the module docstring."""

    def __init__(self):
        self._known: dict[str, object] = {}  # name -> Interval, or a tuple of them

    def constant(self, name: str, tensor: torch.Tensor) -> None:
        values = tensor.double()
        if values.numel() == 0 or not bool(torch.isfinite(values).all()):
            self._known[name] = None
        else:
            self._known[name] = (float(values.min()), float(values.max()))

    def of(self, arg) -> Interval:
        """Interval of a raw graph argument (a reference, a number, or anything else)."""
        if isinstance(arg, (bool, int, float)):
            return (float(arg), float(arg))
        name = getattr(arg, "name", None)
        known = self._known.get(name) if name is not None else None
        return known if isinstance(known, tuple) else None  # lists: multi-output nodes

    def step(self, name: str, fn, raw_args: tuple, raw_kwargs: dict, args: list,
             value) -> str | None:
        """Record node ``name``'s interval; return why one of its indices may be out of range
        (None when all are proven in range). ``args`` are the meta tensors bound to it."""
        if fn is operator.getitem:
            parent = self._known.get(raw_args[0].name)
            self._known[name] = parent[raw_args[1]] if isinstance(parent, list) else parent
            return None
        packet = fn._opname
        try:
            problem = self._index_problem(packet, raw_args, args)
        except (IndexError, TypeError, KeyError, AttributeError):
            problem = "its index arguments have a form the range check does not know"
        try:
            known = self._transfer(packet, fn._overloadname, raw_args, raw_kwargs, args,
                                   value)
        except (IndexError, TypeError, KeyError, AttributeError, ValueError):
            known = None  # an argument layout without a rule: nothing is known
        self._known[name] = _fits(known, value)
        return problem

    def _index_problem(self, packet: str, raw_args: tuple, args: list) -> str | None:
        if packet in ("gather", "index_select"):
            checks = [(raw_args[2], _dim_size(args[0], args[1]), False)]
        elif packet == "index":
            checks = [(raw, args[0].shape[i], True) for i, raw in enumerate(raw_args[1])
                      if raw is not None]
        else:
            return None
        for raw, n, wraps in checks:
            low = -n if wraps else 0
            iv = self.of(raw)
            if iv is None or iv[0] < low or iv[1] > n - 1:
                seen = "of unknown range" if iv is None else f"in [{iv[0]:g}, {iv[1]:g}]"
                return (f"an index {seen} may fall outside 0..{n - 1}, the dimension of size "
                        f"{n} it indexes, for some trajectory; clamp it first, e.g. "
                        f"idx.clamp(0, {n - 1}), or use argmin/argmax of that dimension")
        return None

    def _transfer(self, packet: str, overload: str, a: tuple, kw: dict, args: list, value):
        of = self.of
        multi = isinstance(value, (list, tuple))
        if packet in SAME_VALUES:
            return [of(a[0])] * len(value) if multi else of(a[0])
        if packet in BOOLEAN:
            return (0.0, 1.0)
        if packet in ARG_INDICES:
            dim = a[1] if len(a) > 1 else kw.get("dim")
            return (0.0, float(_dim_size(args[0], dim) - 1))
        if packet in WITH_INDICES:
            if multi:  # (values, indices) along a dimension
                position = 2 if packet == "topk" else 1
                dim = a[position] if len(a) > position else kw.get("dim", -1)
                return [of(a[0]), (0.0, float(_dim_size(args[0], dim) - 1))]
            if packet in ("max", "min") and len(a) > 1:  # max.other: elementwise
                return _clamped(of(a[0]), of(a[1]), None) if packet == "max" else \
                    _clamped(of(a[0]), None, of(a[1]))
            return of(a[0])
        if packet in CONSTANT_FILL:
            return (float(CONSTANT_FILL[packet]),) * 2
        if packet in ("full", "full_like", "scalar_tensor", "new_full"):
            return of(a[2] if packet == "new_full" else (a[0] if packet == "scalar_tensor"
                                                         else a[1]))
        if packet == "eye":
            return (0.0, 1.0)
        if packet == "arange":
            n = value.numel()
            start, step = (0.0, 1.0) if overload == "default" else (float(a[0]), 1.0)
            if overload == "start_step":
                step = float(a[2])
            last = start + max(n - 1, 0) * step
            return (min(start, last), max(start, last))
        if packet == "linspace" and all(isinstance(x, (int, float)) for x in a[:2]):
            return (float(min(a[0], a[1])), float(max(a[0], a[1])))
        if packet in ("cat", "stack"):
            return _union(*(of(x) for x in a[0]))
        if packet == "where":
            return _union(of(a[1]), of(a[2]))
        if packet == "_to_copy":
            if value.dtype == torch.bool:
                return (0.0, 1.0)
            if not value.is_floating_point() and args[0].is_floating_point():
                return None  # a float may be NaN, whatever its interval says
            return of(a[0])
        return self._arithmetic(packet, a, kw, value)

    def _arithmetic(self, packet: str, a: tuple, kw: dict, value) -> Interval:
        of = self.of
        x = of(a[0]) if a else None
        if packet in ("clamp", "clamp_min", "clamp_max"):
            low = kw.get("min", a[1] if len(a) > 1 and packet != "clamp_max" else None)
            high = kw.get("max", a[2] if packet == "clamp" and len(a) > 2 else
                          (a[1] if packet == "clamp_max" and len(a) > 1 else None))
            return _clamped(x, None if low is None else of(low), None if high is None else of(high))
        if packet == "maximum":
            return _clamped(x, of(a[1]), None)
        if packet == "minimum":
            return _clamped(x, None, of(a[1]))
        if packet in ("add", "sub"):  # self + alpha * other, self - alpha * other
            return _shift(x, _scaled(of(a[1]), of(kw.get("alpha", 1))),
                          1 if packet == "add" else -1)
        if packet == "rsub":  # other - alpha * self
            return _shift(of(a[1]), _scaled(x, of(kw.get("alpha", 1))), -1)
        if packet == "mul":
            return _scaled(x, of(a[1]))
        if packet == "neg":
            return None if x is None else (-x[1], -x[0])
        if packet in ("floor", "ceil", "round", "trunc"):
            return None if x is None or not all(map(math.isfinite, x)) else \
                (float(math.floor(x[0])), float(math.ceil(x[1])))
        if packet == "abs":
            return None if x is None else (0.0 if x[0] <= 0 <= x[1] else min(map(abs, x)),
                                           max(map(abs, x)))
        if packet == "relu":
            return None if x is None else (max(x[0], 0.0), max(x[1], 0.0))
        if packet in ("sign", "sgn"):
            return (-1.0, 1.0)
        if packet == "sigmoid":
            return (0.0, 1.0)
        if packet == "remainder":
            d = of(a[1])
            if d is None or d[0] <= 0 or not math.isfinite(d[1]):
                return None
            return (0.0, d[1] if value.is_floating_point() else d[1] - 1)
        if packet == "div":
            d = of(a[1])
            if x is None or d is None or d[0] <= 0:
                return None
            quotient = _scaled(x, (1.0 / d[1], 1.0 / d[0]))
            if quotient is None or kw.get("rounding_mode") is None:
                return quotient
            return (float(math.floor(quotient[0])), float(math.ceil(quotient[1]))) \
                if all(map(math.isfinite, quotient)) else None
        return None

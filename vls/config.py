"""Dataclass configs: YAML presets, ``--set a.b=value`` overrides, resolved-config dumps.

Every component owns one dataclass (``SteeringConfig``, ``PerceptionConfig`` …) that validates
itself in ``__post_init__``. This module turns nested dicts into those dataclasses and back,
without ever evaluating code: override values are parsed as YAML scalars only.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


def to_dict(cfg: Any) -> Any:
    """Dataclass (possibly nested) -> plain dict of JSON/YAML-safe values."""
    if dataclasses.is_dataclass(cfg):
        return {f.name: to_dict(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, (list, tuple)):
        return [to_dict(v) for v in cfg]
    if isinstance(cfg, dict):
        return {k: to_dict(v) for k, v in cfg.items()}
    return cfg


def _coerce(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a mapping for {tp.__name__}, got {value!r}")
        return from_dict(tp, value, where)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(arg, value, where)
            except (TypeError, ValueError):
                continue
        raise ValueError(f"{where}: {value!r} does not fit {tp}")
    if origin is typing.Literal:
        if value not in typing.get_args(tp):
            raise ValueError(f"{where}: {value!r} is not one of {typing.get_args(tp)}")
        return value
    if origin in (list, tuple):
        (item_tp, *_) = typing.get_args(tp) or (Any,)
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{where}: expected a list, got {value!r}")
        items = [_coerce(item_tp, v, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a mapping, got {value!r}")
        return dict(value)
    if tp is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        return _finite(float(value), where)
    if tp is float and isinstance(value, str):  # YAML 1.1 reads "3e-3" (no dot) as a string
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"{where}: expected a number, got {value!r}") from None
        return _finite(number, where)
    if tp is int and isinstance(value, bool):
        raise ValueError(f"{where}: expected an int, got {value!r}")
    if tp in (int, str, bool) and not isinstance(value, tp):
        raise ValueError(f"{where}: expected {tp.__name__}, got {value!r}")
    return value


def _finite(value: float, where: str) -> float:
    """Every float option is a finite number: nan and inf are refused (None means "unbounded"
    where a field allows it)."""
    if not math.isfinite(value):
        raise ValueError(f"{where}: {value!r} is not a finite number")
    return value


def from_dict(cls: type[T], data: dict, where: str | None = None) -> T:
    """Plain dict -> dataclass ``cls``; unknown keys are an error that lists the valid ones."""
    where = where or cls.__name__
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = set(data) - names
    if unknown:
        raise ValueError(f"{where}: unknown option(s) {sorted(unknown)}; valid: {sorted(names)}")
    kwargs = {k: _coerce(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    return cls(**kwargs)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"steering.lambda_max=20"`` -> (["steering", "lambda_max"], 20). Values are YAML scalars."""
    if "=" not in text:
        raise ValueError(f"override {text!r} must look like key.sub=value")
    key, raw = text.split("=", 1)
    path = [p for p in key.strip().split(".") if p]
    if not path:
        raise ValueError(f"override {text!r} has an empty key")
    return path, yaml.safe_load(raw) if raw.strip() else ""


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a copy of nested dict ``data`` with each ``a.b=value`` applied."""
    out = json.loads(json.dumps(data))
    for text in overrides:
        path, value = parse_override(text)
        node = out
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"override {text!r}: {part!r} is not a section")
        node[path[-1]] = value
    return out


def file_path(path: str | Path, what: str = "file") -> Path:
    """``path`` as a Path when it names something that is not a folder; else a one-line error."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist")
    if path.is_dir():
        raise ValueError(f"{what} {path} is a folder, not a file")
    return path


def read_text_file(path: str | Path, what: str = "file") -> str:
    """The text of a user-given file, or a one-line error: missing, a folder, unreadable, binary."""
    path = file_path(path, what)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{what} {path} cannot be read: {exc.strerror or exc}") from None
    if b"\0" in raw[:8192]:
        raise ValueError(f"{what} {path} is a binary file, not text")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{what} {path} is not UTF-8 text (byte {exc.start})") from None


def load_yaml(path: str | Path, what: str = "config file") -> dict:
    """A YAML mapping from ``path``; malformed YAML is a one-line ValueError naming the file,
    line and column."""
    path = Path(path)
    text = read_text_file(path, what)
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ValueError(f"{what} {path} is not valid YAML{at}: {problem}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{what} {path} must hold a mapping at the top level")
    return data


def build_config(
    cls: type[T], file: str | Path | None = None, overrides: list[str] | None = None,
    base: dict | None = None,
) -> T:
    """Defaults of ``cls`` <- ``base`` dict <- YAML ``file`` <- ``--set`` overrides."""
    data = to_dict(cls()) if base is None else json.loads(json.dumps(base))
    if file is not None:
        data = _deep_merge(data, load_yaml(file))
    data = apply_overrides(data, overrides or [])
    return from_dict(cls, data)


def _deep_merge(a: dict, b: dict) -> dict:
    out = dict(a)
    for k, v in b.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def field_docs(cls: type) -> dict[str, str]:
    """``{field: doc}`` from a config dataclass's docstring, where fields are documented as
    ``name: text`` (or ``a / b: text``, ``a, b: text``; several per line joined by ``; ``)
    with continuation lines below; a blank line ends a field's text."""
    names = {f.name for f in dataclasses.fields(cls)}
    docs: dict[str, str] = {}
    current: list[str] = []
    key_re = re.compile(r"^([A-Za-z_][\w ,/]*?):(?:\s+(.*))?$")

    def keys_of(text: str) -> tuple[list[str], str] | None:
        m = key_re.match(text)
        if not m:
            return None
        keys = [k.strip() for k in re.split(r"[,/]", m.group(1))]
        return (keys, (m.group(2) or "").strip()) if keys and all(k in names for k in keys) else None

    for line in (cls.__doc__ or "").splitlines():
        if not line.strip():
            current = []
            continue
        for part in re.split(r";\s+(?=[A-Za-z_][\w ,/]*?:(?:\s|$))", line.strip()):
            found = keys_of(part)
            if found:
                current = found[0]
                for k in current:
                    docs[k] = found[1]
            elif current:
                for k in current:
                    docs[k] = f"{docs[k]} {part}".strip()
    return {k: v.rstrip(";").strip() for k, v in docs.items()}


def describe(cls: type, prefix: str = "", value: Any = None) -> list[dict[str, str]]:
    """Every key of config dataclass ``cls``, nested sections flattened to ``a.b``: rows of
    ``{"key", "type", "default", "doc"}`` in field order. ``value``: an instance whose values
    are the defaults to show (e.g. a run config with its preset applied); default ``cls()``."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    value = cls() if value is None else value
    defaults = to_dict(value)
    rows = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        tp = hints[f.name]
        key = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp):
            doc = docs.get(f.name) or (tp.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
            rows.append({"key": key, "type": f"section ({tp.__name__})", "default": "", "doc": doc})
            rows.extend(describe(tp, key + ".", getattr(value, f.name)))
            continue
        rows.append({"key": key, "type": _type_name(tp), "default": json.dumps(defaults[f.name]),
                     "doc": docs.get(f.name, "")})
    return rows


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return " \\| ".join(json.dumps(a) for a in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " \\| ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is not None:
        args = ", ".join(_type_name(a) for a in typing.get_args(tp))
        return f"{origin.__name__}[{args}]"
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", str(tp))


def save_config(cfg: Any, path: str | Path) -> None:
    """Write the resolved config as YAML beside an output."""
    Path(path).write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))

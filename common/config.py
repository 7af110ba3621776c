"""The one config loader: YAML files into frozen, validated dataclasses.

Each stage declares its config as a frozen dataclass whose fields carry their limits in
metadata (see `param`). `load(cls, path)` reads a YAML mapping, rejects unknown keys, checks
types and limits, builds nested dataclasses and lists of them, and then runs the dataclass's
own `check()` for constraints across fields. Every problem is reported as a `ConfigError`
whose message reads `file: field: what is wrong`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from pathlib import Path
from typing import Any, Literal, get_args, get_origin, get_type_hints

import yaml

from common.errors import ConfigError

PROJECT_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = PROJECT_ROOT / "config"


def param(default: Any = dataclasses.MISSING, *, ge: float | None = None, gt: float | None = None,
          le: float | None = None, lt: float | None = None, doc: str = "", default_factory: Any = dataclasses.MISSING):
    """A dataclass field with limits checked by the loader. `ge/gt/le/lt` bound numbers (and every item of a tuple)."""
    md = {"ge": ge, "gt": gt, "le": le, "lt": lt, "doc": doc}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=md)
    return dataclasses.field(default=default, metadata=md)


class FieldProblem(ValueError):
    """Raised by a dataclass's `check()` to name the field at fault."""

    def __init__(self, field: str, problem: str):
        super().__init__(f"{field}: {problem}")
        self.field, self.problem = field, problem


def _fail(source: str, path: str, problem: str):
    raise ConfigError(source, path, problem)


def _type_name(tp) -> str:
    if tp is float:
        return "a number"
    if tp is int:
        return "a whole number"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    return getattr(tp, "__name__", str(tp))


def _check_limits(source: str, path: str, v: float, md: dict):
    ge, gt, le, lt = md.get("ge"), md.get("gt"), md.get("le"), md.get("lt")
    if ge is not None and v < ge:
        _fail(source, path, f"must be >= {ge}, got {v}")
    if gt is not None and v <= gt:
        _fail(source, path, f"must be > {gt}, got {v}")
    if le is not None and v > le:
        _fail(source, path, f"must be <= {le}, got {v}")
    if lt is not None and v >= lt:
        _fail(source, path, f"must be < {lt}, got {v}")


def _convert(source: str, path: str, tp, value, md: dict):
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if value is None:
            if type(None) in get_args(tp):
                return None
            _fail(source, path, "must not be empty")
        return _convert(source, path, args[0], value, md)
    if origin is Literal:
        choices = get_args(tp)
        if value not in choices:
            # YAML reads `0` as an int; choices are strings like "0".
            if str(value) in choices:
                return str(value)
            _fail(source, path, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        return _build(source, path, tp, value)
    if origin in (tuple, list):
        if not isinstance(value, (list, tuple)):
            _fail(source, path, f"must be a list, got {value!r}")
        args = get_args(tp)
        if origin is tuple and args and args[-1] is not Ellipsis and len(args) != len(value):
            _fail(source, path, f"must have {len(args)} items, got {len(value)}")
        item_types = [args[0]] * len(value) if (origin is list or (args and args[-1] is Ellipsis)) else list(args)
        out = [_convert(source, f"{path}[{i}]", t, v, md) for i, (t, v) in enumerate(zip(item_types, value))]
        return tuple(out)
    if tp is bool:
        if not isinstance(value, bool):
            _fail(source, path, f"must be true or false, got {value!r}")
        return value
    if tp in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            _fail(source, path, f"must be {_type_name(tp)}, got {value!r}")
        if tp is int and not float(value).is_integer():
            _fail(source, path, f"must be a whole number, got {value!r}")
        v = tp(value)
        if not math.isfinite(v):
            _fail(source, path, f"must be finite, got {value!r}")
        _check_limits(source, path, v, md)
        return v
    if tp is str:
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            _fail(source, path, f"must be a string, got {value!r}")
        return str(value)
    if tp is Any:
        return value
    raise TypeError(f"config loader: unsupported field type {tp!r} at {path}")


def _build(source: str, path: str, cls, data):
    if data is None:
        data = {}
    if not isinstance(data, dict):
        _fail(source, path or "(top level)", f"must be a mapping of field names to values, got {type(data).__name__}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            near = difflib.get_close_matches(str(key), fields, n=1)
            hint = f" (did you mean '{near[0]}'?)" if near else f" (known fields: {', '.join(fields)})"
            _fail(source, f"{path}.{key}" if path else str(key), f"unknown field{hint}")
    kwargs = {}
    for name, f in fields.items():
        sub = f"{path}.{name}" if path else name
        if name in data:
            kwargs[name] = _convert(source, sub, hints[name], data[name], dict(f.metadata))
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            _fail(source, sub, "is required but missing")
    try:
        obj = cls(**kwargs)
    except FieldProblem as e:
        _fail(source, f"{path}.{e.field}" if path else e.field, e.problem)
    except (ValueError, TypeError) as e:
        _fail(source, path or "(top level)", str(e))
    check = getattr(obj, "check", None)
    if callable(check):
        try:
            check()
        except FieldProblem as e:
            _fail(source, f"{path}.{e.field}" if path else e.field, e.problem)
    return obj


def from_dict(cls, data: dict, source: str = "<dict>"):
    """Build and validate `cls` from a plain mapping (same rules as a file)."""
    return _build(source, "", cls, data)


def read_yaml(path: str | Path) -> Any:
    p = Path(path)
    if not p.exists():
        raise ConfigError(str(p), "", "file not found")
    if p.is_dir():
        raise ConfigError(str(p), "", "is a directory, expected a YAML file")
    try:
        return yaml.safe_load(p.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "(parse)"
        raise ConfigError(str(p), where, f"not valid YAML: {getattr(e, 'problem', e)}") from None
    except UnicodeDecodeError:
        raise ConfigError(str(p), "", "not a text file") from None


def load(cls, path: str | Path):
    """Read `path` (YAML) into a validated instance of the frozen dataclass `cls`."""
    return _build(str(path), "", cls, read_yaml(path))


def load_stage(cls, name: str, config_dir: str | Path | None = None):
    """Load `config/<name>.yaml` into `cls`; defaults when the file does not exist."""
    p = Path(config_dir or CONFIG_DIR) / f"{name}.yaml"
    return load(cls, p) if p.exists() else cls()


def to_dict(obj) -> Any:
    """A dataclass (possibly nested) as plain Python data, for JSON output."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    return obj


def named_yaml(name_or_path: str | Path, folder: Path, what: str) -> Path:
    """A shipped file by name (`folder/NAME.yaml`) or a path to a YAML file; a clear error listing
    the shipped names when neither exists."""
    s = str(name_or_path)
    p = Path(s)
    if s.endswith((".yaml", ".yml")) or p.exists() or "/" in s:
        return p
    q = Path(folder) / f"{s}.yaml"
    if not q.exists():
        known = ", ".join(sorted(x.stem for x in Path(folder).glob("*.yaml")))
        raise ConfigError(s, "", f"no such {what}; give a path to a YAML file or one of: {known}")
    return q

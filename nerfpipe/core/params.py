"""The machinery behind the typed, frozen configs built from ``params.yaml``.

Every check runs before any data is read or any model is built: an unknown key, a wrong type or an
out-of-range value raises :class:`ConfigError` naming the full key path (``ablate2d.configs.l5.width``),
the bad value and what is allowed.

Constraints live in field metadata: ``spec(default, lo=..., hi=..., choices=...)``. Dataclass defaults serve
library callers and tests; stages build with ``strict=True``, so a result-shaping knob missing from params.yaml
is an error instead of an invisible code default (docs/CONVENTIONS.md). Fields whose default is ``None`` mean
"does not apply" (e.g. ``time_freqs`` of a static field) and may be left out.
"""
from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import field
from pathlib import Path
from typing import Any, Literal, Mapping

import yaml

from nerfpipe.core.errors import UserError

PARAMS_FILE = "params.yaml"


class ConfigError(UserError, ValueError):
    """A params.yaml value that is missing, unknown, of the wrong type or out of range."""


def spec(default: Any = dataclasses.MISSING, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, choices: tuple | None = None, default_factory: Any = dataclasses.MISSING):
    """A dataclass field with a range (``lo <= v <= hi``, or ``lo < v`` if ``lo_open``) or a set of choices (for a
    list, of each of its items; a callable gives them when a config is built, so a registry read there may grow)."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices}
    if default_factory is not dataclasses.MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is tuple:
        return f"a list of {_type_name(typing.get_args(tp)[0])}"
    if origin is dict:
        return f"a mapping of names to {_type_name(typing.get_args(tp)[1])}"
    if dataclasses.is_dataclass(tp):
        return f"a mapping with keys {', '.join(f.name for f in dataclasses.fields(tp))}"
    if tp is type(None):
        return "null"
    return {int: "an integer", float: "a number", bool: "true/false", str: "a string"}.get(tp, str(tp))


def _convert(value: Any, tp: Any, path: str, strict: bool = False) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for option in typing.get_args(tp):
            try:
                return _convert(value, option, path, strict)
            except ConfigError as exc:
                errors.append(exc)
        raise ConfigError(f"{path}: got {value!r}, expected {_type_name(tp)}")
    if tp is type(None):
        if value is None:
            return None
        raise ConfigError(f"{path}: got {value!r}, expected null")
    if origin is Literal:
        allowed = typing.get_args(tp)
        if value not in allowed or isinstance(value, bool) != any(isinstance(a, bool) for a in allowed):
            raise ConfigError(f"{path}: got {value!r}, allowed: {', '.join(repr(a) for a in allowed)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: got {value!r}, expected {_type_name(tp)}")
        item_tp = typing.get_args(tp)[0]
        return tuple(_convert(v, item_tp, f"{path}[{i}]", strict) for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}: got {value!r}, expected {_type_name(tp)}")
        key_tp, val_tp = typing.get_args(tp)
        out = {}
        for k, v in value.items():
            if not isinstance(k, str) or not k.replace("_", "").isalnum():
                raise ConfigError(f"{path}: key {k!r} must be a name of letters, digits or '_' "
                                  f"('-' separates the name from the seed in run names)")
            out[k] = _convert(v, val_tp, f"{path}.{k}", strict)
        return out
    if dataclasses.is_dataclass(tp):
        return build(tp, value, path, strict=strict)
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        number = None
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            number = float(value)
        elif isinstance(value, str):  # YAML 1.1 reads 1e-3 (no dot) as a string
            try:
                number = float(value)
            except ValueError:
                pass
        if number is not None:
            if not math.isfinite(number):
                raise ConfigError(f"{path}: got {value!r}, expected a finite number")
            return number
    elif tp is str:
        if isinstance(value, str):
            return value
    else:
        raise TypeError(f"unsupported config type {tp!r} at {path}")
    raise ConfigError(f"{path}: got {value!r} ({type(value).__name__}), expected {_type_name(tp)}")


def _check_range(value: Any, meta: Mapping, path: str) -> None:
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    if value is None:
        return
    if callable(choices):
        choices = tuple(choices())
    if choices is not None:
        for item_path, item in ([(f"{path}[{i}]", v) for i, v in enumerate(value)] if isinstance(value, tuple)
                                else [(path, value)]):
            if item not in choices:
                raise ConfigError(f"{item_path}: got {item!r}, allowed: {', '.join(repr(c) for c in choices)}")
    items = value if isinstance(value, tuple) else (value,)
    for v in items:
        if not isinstance(v, (int, float)) or isinstance(v, bool):
            continue
        too_low = lo is not None and (v <= lo if meta.get("lo_open") else v < lo)
        too_high = hi is not None and v > hi
        if too_low or too_high:
            low = "" if lo is None else (f"> {lo}" if meta.get("lo_open") else f">= {lo}")
            high = "" if hi is None else f"<= {hi}"
            raise ConfigError(f"{path}: got {v!r}, allowed: {' and '.join(s for s in (low, high) if s)}")


def build(cls: type, raw: Any, path: str, *, strict: bool = False):
    """Build dataclass ``cls`` from mapping ``raw``; ``path`` is the key path used in error messages.

    ``strict``: every field whose default is not None must be given (stages: knobs live in params.yaml)."""
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError(f"{path}: got {raw!r}, expected {_type_name(cls)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        raise ConfigError(f"{path}.{unknown[0]}: unknown key; allowed keys: {', '.join(fields)}")
    kwargs = {}
    for name, f in fields.items():
        key_path = f"{path}.{name}"
        if name in raw:
            value = _convert(raw[name], hints[name], key_path, strict)
        elif f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
            if strict and f.default is not None:
                raise ConfigError(f"{key_path}: missing; every knob that shapes a result is a param "
                                  f"(docs/CONVENTIONS.md), expected {_type_name(hints[name])}")
            continue
        else:
            raise ConfigError(f"{key_path}: missing; expected {_type_name(hints[name])}")
        _check_range(value, f.metadata, key_path)
        kwargs[name] = value
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(path)
    return obj


def load_params(path: str | Path = PARAMS_FILE) -> dict:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: params file not found")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of stage sections at the top level")
    return data


def section(params: Mapping, key_path: str, params_file: str | Path = PARAMS_FILE) -> Any:
    """The node at dotted ``key_path`` (e.g. ``pretrain.models.tnerf``) of the params mapping."""
    node: Any = params
    walked = []
    for part in key_path.split("."):
        walked.append(part)
        if not isinstance(node, Mapping) or part not in node:
            raise ConfigError(f"{'.'.join(walked)}: missing section in {params_file}")
        node = node[part]
    return node


def load_section(cls: type, key_path: str, params: Mapping | None = None, params_file: str | Path = PARAMS_FILE,
                 *, keys: tuple[str, ...] | None = None, strict: bool = True, defaults: str | tuple[str, ...] = ()):
    """Build ``cls`` from the dotted section ``key_path`` (e.g. ``data.static``) of params.yaml, strictly.

    ``keys``: read only these keys of the section (a stage reads exactly the params it declares in dvc.yaml);
    each must be present, the other fields keep their defaults.
    ``defaults``: dotted sections whose keys the section starts from, lowest first (e.g. ``("nerf.field",
    "pretrain.defaults")`` for ``pretrain.models.tnerf``); the section's own keys win.
    """
    params = load_params(params_file) if params is None else params
    node = section(params, key_path, params_file)
    if keys is not None:
        if not isinstance(node, Mapping):
            raise ConfigError(f"{key_path}: got {node!r}, expected a mapping")
        missing = [k for k in keys if k not in node]
        if strict and missing:
            raise ConfigError(f"{key_path}.{missing[0]}: missing; every knob that shapes a result is a param "
                              f"(docs/CONVENTIONS.md)")
        node = {k: node[k] for k in keys if k in node}
        strict = False
    layers = (defaults,) if isinstance(defaults, str) else tuple(defaults)
    if layers:
        merged = {}
        for layer in (*layers, key_path):
            base = node if layer == key_path else section(params, layer, params_file)
            if not isinstance(base, Mapping):
                raise ConfigError(f"{layer}: got {base!r}, expected a mapping")
            merged.update({k: base[k] for k in base})
        node = merged
    return build(cls, node, key_path, strict=strict)


def load_list(key_path: str, params: Mapping, item_type: type = int, params_file: str | Path = PARAMS_FILE, *,
              allow_empty: bool = False) -> tuple:
    """A list param such as ``pretrain.seeds``: a list of distinct ``item_type`` (non-empty unless allowed)."""
    value = _convert(section(params, key_path, params_file), tuple[item_type, ...], key_path)
    if not value and not allow_empty:
        raise ConfigError(f"{key_path}: empty; give at least one")
    if len(set(value)) != len(value):
        raise ConfigError(f"{key_path}: {list(value)} has repeated entries")
    return value


def member_names(key_path: str, params: Mapping, params_file: str | Path = PARAMS_FILE) -> tuple[str, ...]:
    """The names of a mapping of named members (``train_static.variants``), without reading the members."""
    node = section(params, key_path, params_file)
    if not isinstance(node, Mapping) or not node:
        raise ConfigError(f"{key_path}: expected a non-empty mapping of named entries, got {node!r}")
    for k in node:
        if not isinstance(k, str) or not k.replace("_", "").isalnum():
            raise ConfigError(f"{key_path}: key {k!r} must be a name of letters, digits or '_'")
    return tuple(node)


Precision = Literal["auto", "fp32", "bf16"]  # auto: bf16 where matmuls run natively in it

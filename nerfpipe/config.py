"""Typed, frozen configs built from ``params.yaml``, one dataclass per stage section.

Every check runs before any data is read or any model is built: an unknown key, a wrong type or an
out-of-range value raises :class:`ConfigError` naming the full key path (``ablate2d.configs.l5.width``),
the bad value and what is allowed.

Constraints live in field metadata: ``spec(default, lo=..., hi=..., choices=...)``.
"""
from __future__ import annotations

import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping

import yaml

PARAMS_FILE = "params.yaml"


class ConfigError(ValueError):
    """A params.yaml value that is missing, unknown, of the wrong type or out of range."""


def spec(default: Any = dataclasses.MISSING, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, choices: tuple | None = None, default_factory: Any = dataclasses.MISSING):
    """A dataclass field with a range (``lo <= v <= hi``, or ``lo < v`` if ``lo_open``) or a set of choices."""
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


def _convert(value: Any, tp: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for option in typing.get_args(tp):
            try:
                return _convert(value, option, path)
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
        return tuple(_convert(v, item_tp, f"{path}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{path}: got {value!r}, expected {_type_name(tp)}")
        key_tp, val_tp = typing.get_args(tp)
        out = {}
        for k, v in value.items():
            if not isinstance(k, str) or not k.replace("_", "").replace("-", "").isalnum():
                raise ConfigError(f"{path}: key {k!r} must be a name of letters, digits, '_' or '-'")
            out[k] = _convert(v, val_tp, f"{path}.{k}")
        return out
    if dataclasses.is_dataclass(tp):
        return build(tp, value, path)
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if isinstance(value, str):  # YAML reads 1e-3 (no dot) as a string
            try:
                return float(value)
            except ValueError:
                pass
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
    if choices is not None and value not in choices:
        raise ConfigError(f"{path}: got {value!r}, allowed: {', '.join(repr(c) for c in choices)}")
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


def build(cls: type, raw: Any, path: str):
    """Build dataclass ``cls`` from mapping ``raw``; ``path`` is the key path used in error messages."""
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
            value = _convert(raw[name], hints[name], key_path)
        elif f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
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


def load_section(cls: type, key_path: str, params: Mapping | None = None, params_file: str | Path = PARAMS_FILE):
    """Build ``cls`` from the dotted section ``key_path`` (e.g. ``data.static``) of params.yaml."""
    node: Any = load_params(params_file) if params is None else params
    walked = []
    for part in key_path.split("."):
        walked.append(part)
        if not isinstance(node, Mapping) or part not in node:
            raise ConfigError(f"{'.'.join(walked)}: missing section in {params_file}")
        node = node[part]
    return build(cls, node, key_path)


# --------------------------------------------------------------------------------------------------
# Shared pieces
# --------------------------------------------------------------------------------------------------

Precision = Literal["fp32", "bf16"]


# --------------------------------------------------------------------------------------------------
# data.image / prepare_image, ablate2d, table2d  (report Sec. 2, Table 1)
# --------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ImageDataConfig:
    image: str = "astronaut"          # a skimage.data name, or a path to an image file
    image_size: int = spec(256, lo=8, hi=4096)


@dataclass(frozen=True)
class Fit2DModelConfig:
    layers: int = spec(4, lo=1, hi=16)        # hidden layers of `width` units (ReLU), then a sigmoid RGB layer
    width: int = spec(256, lo=1, hi=8192)
    freqs: int = spec(10, lo=0, hi=16)        # PE frequencies L: sin/cos(2^k pi x) for k < L
    pe: bool = True


@dataclass(frozen=True)
class Fit2DTrainConfig:
    epochs: int = spec(40, lo=1, hi=100000)
    batch_size: int = spec(4096, lo=1, hi=1 << 24)
    lr: float = spec(1e-3, lo=0.0, lo_open=True, hi=1.0)
    lr_final: float = spec(1e-4, lo=0.0, lo_open=True, hi=1.0)   # exponential decay to this at the end
    precision: Precision = "bf16"
    seed: int = spec(0, lo=0)
    log_every: int = spec(10, lo=1)


@dataclass(frozen=True)
class Ablate2DConfig:
    train: Fit2DTrainConfig = spec(default_factory=Fit2DTrainConfig)
    configs: dict[str, Fit2DModelConfig] = spec(default_factory=dict)

    def validate(self, path: str) -> None:
        if not self.configs:
            raise ConfigError(f"{path}.configs: empty; give at least one named config")


# --------------------------------------------------------------------------------------------------
# data.static / data.dynamic (issue 3)
# --------------------------------------------------------------------------------------------------

PROCEDURAL = "procedural"
SceneTestSplit = Literal["test", "val"]


def _check_scene_source(source: str, key_path: str) -> None:
    """A real source must be an existing scene folder (read in place); checked before any rendering."""
    if source == PROCEDURAL:
        return
    root = Path(source)
    if not root.is_dir():
        raise ConfigError(f"{key_path}: got {source!r}, but {root.resolve()} is not a folder; "
                          f"allowed: {PROCEDURAL!r} or the path of a Blender/D-NeRF scene folder")
    if not (root / "transforms_train.json").is_file():
        raise ConfigError(f"{key_path}: got {source!r}, but {root.resolve()} has no transforms_train.json; "
                          f"allowed: {PROCEDURAL!r} or the path of a Blender/D-NeRF scene folder")


@dataclass(frozen=True)
class StaticSceneConfig:
    source: str = PROCEDURAL                  # or a real scene folder, e.g. ../shared/datasets/nerf_synthetic/lego
    resolution: int = spec(100, lo=8, hi=800)  # render size (procedural) and load size for training
    n_train: int = spec(100, lo=1, hi=1000)   # counts apply to procedural rendering only
    n_val: int = spec(8, lo=1, hi=1000)
    n_test: int = spec(8, lo=1, hi=1000)
    seed: int = spec(0, lo=0)
    supersample: int = spec(2, lo=1, hi=8)    # s x s samples per pixel, averaged in premultiplied alpha
    test_split: SceneTestSplit = "test"       # file split read as "test" ("val" for the D-NeRF lego)
    white_background: bool = True

    def validate(self, path: str) -> None:
        _check_scene_source(self.source, f"{path}.source")


@dataclass(frozen=True)
class DynamicSceneConfig:
    source: str = PROCEDURAL                  # or e.g. ../shared/datasets/dnerf/lego (with test_split: val)
    resolution: int = spec(100, lo=8, hi=800)
    n_train: int = spec(100, lo=2, hi=1000)   # train times 0.0 ... 1.0 evenly, val/test at held-out times
    n_val: int = spec(8, lo=1, hi=1000)
    n_test: int = spec(10, lo=1, hi=1000)
    seed: int = spec(1, lo=0)
    supersample: int = spec(2, lo=1, hi=8)
    test_split: SceneTestSplit = "test"
    white_background: bool = True

    def validate(self, path: str) -> None:
        _check_scene_source(self.source, f"{path}.source")


# --------------------------------------------------------------------------------------------------
# NeRF fields and training: train_static / eval_static (issue 4), pretrain / eval_pretrain (issue 5)
# --------------------------------------------------------------------------------------------------

FieldKind = Literal["nerf5d", "nerf3d", "nerf5d_nope", "tnerf", "dnerf"]
RaySampling = Literal["hierarchical", "occupancy"]


@dataclass(frozen=True)
class FieldConfig:
    """One NeRF variant: the field (network) and its ray samples. The report's exact 5D NeRF is
    ``depth: 8, width: 256, skips: [4], xyz_freqs: 10, dir_freqs: 4, n_coarse: 64, n_fine: 128, fine_network: true``."""
    field: FieldKind = "nerf5d"
    depth: int = spec(8, lo=1, hi=16)
    width: int = spec(256, lo=4, hi=2048)
    skips: tuple[int, ...] = spec((4,), lo=1, hi=15)
    xyz_freqs: int = spec(10, lo=0, hi=16)       # ignored by nerf5d_nope (raw xyz)
    dir_freqs: int = spec(4, lo=0, hi=16)        # ignored by nerf3d / nerf5d_nope
    time_freqs: int = spec(6, lo=0, hi=16)       # tnerf: PE(t); dnerf: PE(t) of the deformation MLP
    deform_depth: int = spec(8, lo=1, hi=16)     # dnerf only
    deform_width: int = spec(256, lo=4, hi=2048)
    n_coarse: int = spec(64, lo=2, hi=1024)      # stratified samples per ray
    n_fine: int = spec(0, lo=0, hi=1024)         # hierarchical (importance) samples per ray; 0 = coarse only
    fine_network: bool = False                   # a separate fine network (NeRF) or the coarse one reused
    # hierarchical: NeRF's stratified + importance samples over [near, far]. occupancy: n_coarse stratified samples
    # over the ray's chord through the scene box, of which only those in occupied grid cells reach the network.
    sampler: RaySampling = "hierarchical"
    scene_bound: float = spec(1.5, lo=0.0, lo_open=True, hi=100.0)   # occupancy: the box [-b, b]^3 holding the scene
    grid_resolution: int = spec(64, lo=2, hi=512)                    # occupancy: cells per box side
    grid_threshold: float = spec(0.01, lo=0.0, hi=1.0)               # occupancy: a cell is kept above this opacity

    def validate(self, path: str) -> None:
        if self.fine_network and self.n_fine == 0:
            raise ConfigError(f"{path}.fine_network: true needs n_fine > 0 (got n_fine: 0)")
        if self.sampler == "occupancy" and (self.n_fine > 0 or self.fine_network):
            raise ConfigError(f"{path}.sampler: 'occupancy' replaces the hierarchical pass; set n_fine: 0 and "
                              f"fine_network: false (got n_fine: {self.n_fine}, fine_network: {self.fine_network})")


@dataclass(frozen=True)
class NeRFTrainConfig:
    steps: int = spec(3000, lo=1, hi=10_000_000)
    batch_rays: int = spec(1024, lo=1, hi=1 << 20)
    lr: float = spec(5e-4, lo=0.0, lo_open=True, hi=1.0)
    lr_final: float = spec(5e-5, lo=0.0, lo_open=True, hi=1.0)   # exponential decay reaches this at `steps`
    precision: Precision = "bf16"
    seed: int = spec(0, lo=0)
    log_every: int = spec(25, lo=1)
    eval_every: int = spec(500, lo=1)             # held-out PSNR on `eval_views` val views
    eval_views: int = spec(2, lo=1, hi=1000)
    checkpoint_every: int = spec(250, lo=1)
    chunk: int = spec(8192, lo=64, hi=1 << 22)    # rays per chunk when rendering whole images
    one_time_per_batch: bool = False              # dynamic only: all rays of a batch from one frame (official D-NeRF)
    grid_update_every: int = spec(16, lo=1)       # sampler occupancy: re-estimate the grid from the field this often


@dataclass(frozen=True)
class TrainStaticConfig:
    train: NeRFTrainConfig = spec(default_factory=NeRFTrainConfig)
    variants: dict[str, FieldConfig] = spec(default_factory=dict)

    def validate(self, path: str) -> None:
        if not self.variants:
            raise ConfigError(f"{path}.variants: empty; give at least one named variant")
        for name, v in self.variants.items():
            if v.field in ("tnerf", "dnerf"):
                raise ConfigError(f"{path}.variants.{name}.field: {v.field!r} is a dynamic field; "
                                  f"allowed here: 'nerf5d', 'nerf3d', 'nerf5d_nope'")


@dataclass(frozen=True)
class EvalConfig:
    chunk: int = spec(8192, lo=64, hi=1 << 22)
    max_views: int = spec(0, lo=0)                # 0 = every test view
    gif_frames: int = spec(24, lo=0, hi=360)      # turntable / time-sweep GIF frames; 0 = none
    gif_resolution: int = spec(100, lo=8, hi=800)


@dataclass(frozen=True)
class PretrainConfig:
    """pretrain: dynamic models trained on data/scenes/dynamic ("pretrained for 50,000 iterations" in the report)."""
    train: NeRFTrainConfig = spec(default_factory=NeRFTrainConfig)
    models: dict[str, FieldConfig] = spec(default_factory=dict)

    def validate(self, path: str) -> None:
        if not self.models:
            raise ConfigError(f"{path}.models: empty; give at least one named model")

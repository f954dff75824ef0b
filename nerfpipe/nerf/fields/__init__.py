"""Fields (networks) of the static NeRF (report Sec. 3), the dynamic T-NeRF / D-NeRF (Sec. 4) and beyond the report,
and the registry of field kinds that configs, the trainer and the report read.

Interface: ``field(x (N, 3), d (N, 3) unit or None, t (N, 1) or None) -> (rgb (N, 3) in [0, 1], sigma (N,) >= 0)``,
fp32 outputs; attributes ``uses_directions`` and ``uses_time`` tell the renderer what to pass.

A new field kind is one class (its own module) plus one :class:`FieldKind` entry in :data:`FIELDS` below
(docs/ARCHITECTURE.md); a knob no kind had before is also a key of ``config.nerf.FieldConfig``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Literal, Mapping

from torch import nn

from nerfpipe.nerf.fields.dnerf import DNeRFField
from nerfpipe.nerf.fields.nerf import NeRFField
from nerfpipe.nerf.fields.planes import TriPlaneField
from nerfpipe.nerf.fields.spacetime import PlanesDeformField, SpaceTimePlanesField

Family = Literal["static", "dynamic"]

# T-NeRF time frequencies. t lies in [0, 1] with 100-200 training frames (spacing 0.005-0.01). With L = 6 the finest
# band sin(2^5 pi t) has half-period 1/32 ~ 3-6 frames: fine enough for the fast scenes (bouncingballs), too coarse
# to memorise single frames, which would break interpolation to the held-out times between training frames.
TNERF_TIME_FREQS = 6
_BASE = dict(xyz_freqs=10, dir_freqs=4, use_directions=True)
_DEFORM_KEYS = ("deform_depth", "deform_width", "deform_skips", "deform_xyz_freqs", "time_freqs", "deform_l1",
                "deform_head_init")


def _default_skips(depth: int) -> tuple[int, ...]:
    """NeRF's skip after layer 4, where the trunk is deep enough to have a layer after it."""
    return (4,) if depth > 5 else ()


def _nerf(**defaults) -> Callable[..., nn.Module]:
    """A :class:`NeRFField` constructor with the kind's defaults; ``skips`` defaults to NeRF's for deep trunks."""
    def construct(**kw) -> nn.Module:
        kw.setdefault("skips", _default_skips(kw.get("depth", 8)))
        return NeRFField(**{**_BASE, **defaults, **kw})
    return construct


def _dnerf(**kw) -> nn.Module:
    """A nerf5d canonical field (``kw`` as for nerf5d) and a deformation MLP: ``deform_depth`` / ``deform_width``
    (default: the canonical depth / width), ``deform_skips`` (default (4,) for deep nets, PE(x) only),
    ``deform_xyz_freqs`` (default: the canonical xyz_freqs), ``time_freqs`` (10), ``deform_l1``, ``deform_head_init``
    ("uniform", torch's default, or "zero": dx = 0 at the start)."""
    depth = kw.get("depth", 8)
    kw.setdefault("skips", _default_skips(depth))
    deform = {k: kw.pop(k) for k in _DEFORM_KEYS if k in kw}
    canonical = NeRFField(**{**_BASE, **kw})
    return DNeRFField(canonical,
                      deform_depth=deform.get("deform_depth", kw.get("depth", 8)),
                      deform_width=deform.get("deform_width", kw.get("width", 256)),
                      deform_skips=deform.get("deform_skips", _default_skips(deform.get("deform_depth", depth))),
                      xyz_freqs=deform.get("deform_xyz_freqs", canonical.xyz_enc.num_freqs),
                      time_freqs=deform.get("time_freqs", 10),
                      include_input=kw.get("include_input", True),
                      deform_l1=deform.get("deform_l1", 0.0),
                      deform_head_init=deform.get("deform_head_init", "uniform"),
                      inplace_relu=kw.get("inplace_relu", True))


def _planes_deform(resolutions, channels, depth, width, dir_freqs, bound, deform_resolutions, time_resolution,
                   deform_depth, deform_width, tv_weight, time_smooth_weight, time_l1_weight,
                   inplace_relu: bool = True) -> nn.Module:
    """A static ``planes`` canonical field (its planes, ``depth`` x ``width`` colour MLP) and a deformation from
    space-time planes (``deform_resolutions`` x ``time_resolution``, the same channels) through a
    ``deform_depth`` x ``deform_width`` MLP."""
    canonical = TriPlaneField(resolutions, channels, depth, width, dir_freqs, bound, inplace_relu)
    return PlanesDeformField(canonical, deform_resolutions, time_resolution, channels, deform_depth, deform_width,
                             tv_weight, time_smooth_weight, time_l1_weight, inplace_relu)


@dataclass(frozen=True)
class FieldKind:
    """One field kind: its name in params (``field: <name>``), the training group it fits, how to build it, and
    which config keys it reads (``knobs``: config key -> constructor argument). A key that only some kinds read and
    that defaults to None in the config must be given exactly for the kinds that list it. ``options``: the code
    paths of :class:`nerfpipe.nerf.model.SpeedOptions` its constructor takes (``inplace_relu``)."""
    name: str
    family: Family
    construct: Callable[..., nn.Module]
    knobs: Mapping[str, str]
    summary: str
    options: tuple[str, ...] = ()     # the speed options (nerf.model.SpeedOptions) its constructor takes
    deforms: bool = False             # has ``deformation(x, t) -> dx`` (the delta map's source, report Sec. 6)

    def kwargs(self, cfg: Any) -> dict:
        """Constructor arguments from a config object (attributes named as the knobs); None means "not given"."""
        out = {}
        for key, arg in self.knobs.items():
            value = getattr(cfg, key)
            if value is not None:
                out[arg] = tuple(value) if isinstance(value, (list, tuple)) else value
        return out


_MLP = {"depth": "depth", "width": "width", "skips": "skips", "sigma_activation": "sigma_activation"}   # NeRF kinds
_RELU = ("inplace_relu",)
_DEFORM = {k: k for k in ("time_freqs", "deform_depth", "deform_width", "deform_skips", "deform_xyz_freqs",
                          "deform_l1", "deform_head_init")}
_PLANES = {"plane_resolutions": "resolutions", "plane_channels": "channels", "depth": "depth", "width": "width",
           "dir_freqs": "dir_freqs", "scene_bound": "bound"}
_SPACETIME = {k: k for k in ("time_resolution", "tv_weight", "time_smooth_weight", "time_l1_weight")}
FIELDS: dict[str, FieldKind] = {k.name: k for k in (
    FieldKind("nerf5d", "static", _nerf(), {**_MLP, "xyz_freqs": "xyz_freqs", "dir_freqs": "dir_freqs"},
              "NeRF: PE(x) trunk, PE(d) colour branch", _RELU),
    FieldKind("nerf3d", "static", _nerf(use_directions=False), {**_MLP, "xyz_freqs": "xyz_freqs"},
              "NeRF without view directions", _RELU),
    FieldKind("nerf5d_nope", "static", _nerf(xyz_freqs=None, dir_freqs=None), dict(_MLP),
              "NeRF on raw x and d, no positional encoding", _RELU),
    FieldKind("planes", "static", TriPlaneField, dict(_PLANES),
              "K-Planes-style xy/xz/yz feature planes and small MLPs (beyond the report)", _RELU),
    FieldKind("tnerf", "dynamic", _nerf(time_freqs=TNERF_TIME_FREQS),
              {**_MLP, "xyz_freqs": "xyz_freqs", "dir_freqs": "dir_freqs", "time_freqs": "time_freqs"},
              "T-NeRF: NeRF with PE(t) as an extra trunk input", _RELU),
    FieldKind("dnerf", "dynamic", _dnerf, {**_MLP, "xyz_freqs": "xyz_freqs", "dir_freqs": "dir_freqs", **_DEFORM},
              "D-NeRF: a deformation MLP (x, t) -> dx into a static canonical NeRF", _RELU, deforms=True),
    FieldKind("kplanes", "dynamic", SpaceTimePlanesField, {**_PLANES, **_SPACETIME},
              "K-Planes-style space (xy, xz, yz) and space-time (xt, yt, zt) feature planes and small MLPs (beyond "
              "the report)", _RELU),
    FieldKind("planes_deform", "dynamic", _planes_deform,
              {**_PLANES, **_SPACETIME, "deform_plane_resolutions": "deform_resolutions",
               "deform_depth": "deform_depth", "deform_width": "deform_width"},
              "D-NeRF's deformation on planes: dx from space-time planes into a static planes field (beyond the "
              "report)", _RELU, deforms=True),
)}


def field_kinds(family: Family | None = None) -> tuple[str, ...]:
    """The registered kinds (of one family)."""
    return tuple(name for name, k in FIELDS.items() if family is None or k.family == family)


def make_field(kind: str, **kw) -> nn.Module:
    """Build a field by kind name; ``kw`` are the constructor's arguments (depth, width, skips, xyz_freqs, ...)."""
    if kind not in FIELDS:
        raise ValueError(f"unknown field kind {kind!r}; allowed: {', '.join(FIELDS)}")
    try:
        return FIELDS[kind].construct(**kw)
    except TypeError as exc:
        raise TypeError(f"make_field({kind!r}): {exc}") from exc


def field_from_config(cfg: Any, **options) -> nn.Module:
    """The field of a config object (``cfg.field`` and the knobs its kind reads); ``options``: code paths that do
    not change results, passed to the kinds that take them."""
    kind = FIELDS[cfg.field]
    return make_field(cfg.field, **kind.kwargs(cfg), **{k: v for k, v in options.items() if k in kind.options})


__all__ = ["DNeRFField", "FIELDS", "FieldKind", "NeRFField", "PlanesDeformField", "SpaceTimePlanesField",
           "TNERF_TIME_FREQS", "TriPlaneField", "field_from_config", "field_kinds", "make_field"]

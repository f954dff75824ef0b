"""Fields (networks) of the static NeRF (report Sec. 3) and the dynamic T-NeRF / D-NeRF (Sec. 4).

Interface: ``field(x (N, 3), d (N, 3) unit or None, t (N, 1) or None) -> (rgb (N, 3) in [0, 1], sigma (N,) >= 0)``,
fp32 outputs; attributes ``uses_directions`` and ``uses_time`` tell the renderer what to pass.
"""
from __future__ import annotations

from torch import nn

from .dnerf import DNeRFField
from .nerf import NeRFField
from .planes import TriPlaneField

# T-NeRF time frequencies. t lies in [0, 1] with 100-200 training frames (spacing 0.005-0.01). With L = 6 the finest
# band sin(2^5 pi t) has half-period 1/32 ~ 3-6 frames: fine enough for the fast scenes (bouncingballs), too coarse
# to memorise single frames, which would break interpolation to the held-out times between training frames.
TNERF_TIME_FREQS = 6

FIELD_KINDS = ("nerf5d", "nerf3d", "nerf5d_nope", "tnerf", "dnerf", "planes")
_DEFORM_KEYS = ("deform_depth", "deform_width", "deform_skips", "deform_xyz_freqs", "time_freqs", "deform_l1",
                "deform_head_init")


def _default_skips(depth: int) -> tuple[int, ...]:
    """NeRF's skip after layer 4, where the trunk is deep enough to have a layer after it."""
    return (4,) if depth > 5 else ()


def make_field(kind: str, **kw) -> nn.Module:
    """Build a field by report name; ``kw`` overrides NeRFField arguments (depth, width, skips, xyz_freqs, ...);
    ``skips`` defaults to NeRF's (4,) for trunks deeper than 5 layers, else none.

    nerf5d: PE 10 / 4 with directions. nerf3d: no directions. nerf5d_nope: raw xyz and directions, no PE.
    tnerf: nerf5d plus PE(t) (``time_freqs``, default 6). dnerf: a nerf5d canonical field (``kw`` as for nerf5d)
    plus a deformation MLP: ``deform_depth`` / ``deform_width`` (default: the canonical depth / width),
    ``deform_skips`` (default (4,), PE(x) only), ``deform_xyz_freqs`` (default: the canonical xyz_freqs),
    ``time_freqs`` (10), ``deform_head_init`` ("uniform", torch's default, or "zero": dx = 0 at the start).
    planes: a :class:`TriPlaneField` (``resolutions``, ``channels``, ``depth`` / ``width`` of its colour MLP,
    ``dir_freqs``, ``bound``); it has no PE(x) trunk, so no ``skips`` or ``xyz_freqs``.
    """
    base = dict(xyz_freqs=10, dir_freqs=4, use_directions=True)
    depth = kw.get("depth", 8)
    try:
        if kind == "planes":
            return TriPlaneField(**kw)
        kw.setdefault("skips", _default_skips(depth))
        if kind == "nerf5d":
            return NeRFField(**{**base, **kw})
        if kind == "nerf3d":
            return NeRFField(**{**base, "use_directions": False, **kw})
        if kind == "nerf5d_nope":
            return NeRFField(**{**base, "xyz_freqs": None, "dir_freqs": None, **kw})
        if kind == "tnerf":
            return NeRFField(**{**base, "time_freqs": TNERF_TIME_FREQS, **kw})
        if kind == "dnerf":
            deform = {k: kw.pop(k) for k in _DEFORM_KEYS if k in kw}
            canonical = NeRFField(**{**base, **kw})
            return DNeRFField(canonical,
                              deform_depth=deform.get("deform_depth", kw.get("depth", 8)),
                              deform_width=deform.get("deform_width", kw.get("width", 256)),
                              deform_skips=deform.get("deform_skips",
                                                      _default_skips(deform.get("deform_depth", depth))),
                              xyz_freqs=deform.get("deform_xyz_freqs", canonical.xyz_enc.num_freqs),
                              time_freqs=deform.get("time_freqs", 10),
                              include_input=kw.get("include_input", True),
                              deform_l1=deform.get("deform_l1", 0.0),
                              deform_head_init=deform.get("deform_head_init", "uniform"))
    except TypeError as exc:
        raise TypeError(f"make_field({kind!r}): {exc}") from exc
    raise ValueError(f"unknown field kind {kind!r}; allowed: {', '.join(FIELD_KINDS)}")


__all__ = ["DNeRFField", "FIELD_KINDS", "NeRFField", "TNERF_TIME_FREQS", "TriPlaneField", "make_field"]

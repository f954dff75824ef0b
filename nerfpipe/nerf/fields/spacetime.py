"""Space-time feature planes in the K-Planes / HexPlane family (Fridovich-Keil et al. 2023; Cao and Johnson 2023),
beyond the report: a dynamic field whose features of (x, t) are read from six learned 2D planes per scale, the
three space planes of :mod:`nerfpipe.nerf.fields.planes` and three space-time planes (xt, yt, zt).

    u = x / b in [-1, 1]^3, v = 2 t - 1 in [-1, 1]
    per scale r: f_r(u, v) = P_xy P_xz P_yz (u)  *  Q_xt(u_x, v) Q_yt(u_y, v) Q_zt(u_z, v)     (bilinear, Hadamard)

The space-time planes start at 1 (K-Planes), so a fresh field is the same at every time; the sparsity term keeps
them at 1 where nothing moves. Two members:

- ``kplanes`` (:class:`SpaceTimePlanesField`): the features decoded as in ``planes`` (density MLP, colour MLP with
  PE(d)) -- the T-NeRF idea on planes;
- ``planes_deform`` (:class:`PlanesDeformField`): the features of (x, t) give dx through a small MLP, and a static
  ``planes`` field is the canonical space at x + dx (dx = 0 at t = 0) -- D-NeRF's idea on planes, so the delta map
  (report Sec. 6) can use it.

Regularisers (K-Planes Sec. 3.2), whose weighted sum a training forward leaves in ``penalty`` for the trainer:
``tv`` (mean squared difference of neighbouring texels of the space planes), ``time_smoothness`` (mean squared
second difference along t of the space-time planes) and ``time_sparsity`` (mean |1 - Q| of the space-time planes).
"""
from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from nerfpipe.core.profiling import phase
from nerfpipe.nerf.checks import check_tensor
from nerfpipe.nerf.fields.nerf import flatten_points, fp32_region
from nerfpipe.nerf.fields.planes import PlaneDecoder, TriPlaneField, sample_planes
from nerfpipe.nerf.mlp import MLP

SPACE_AXES = (0, 1, 2)     # the space-time planes pair x, y, z (columns) with t (rows)


def sample_time_planes(planes: torch.Tensor, u: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Bilinear look-up of three space-time planes ``(3, C, T, R)`` at points ``u (N, 3)`` in [-1, 1] and times
    ``v (N, 1)`` in [-1, 1] (both clamped), multiplied across the planes -> ``(N, C)``. Plane k is indexed by
    (u_k, v): u_k runs along the last axis (columns, R texels), v along rows (T texels); -1 and 1 are the centres of
    the first and last texels."""
    if planes.dim() != 4 or planes.shape[0] != 3:
        raise ValueError(f"time planes have shape {tuple(planes.shape)}: expected (3, C, T, R)")
    check_tensor("u", u, last_dim=3)
    check_tensor("v", v, last_dim=1)
    u = u.reshape(-1, 3).clamp(-1.0, 1.0)
    v = v.reshape(-1, 1).clamp(-1.0, 1.0)
    if u.shape[0] != v.shape[0]:
        raise ValueError(f"u has {u.shape[0]} points but v has {v.shape[0]} times")
    grid = torch.stack([torch.cat([u[:, k:k + 1], v], dim=-1) for k in SPACE_AXES])[:, :, None, :]   # (3, N, 1, 2)
    values = F.grid_sample(planes, grid.to(planes.dtype), mode="bilinear", padding_mode="border",
                           align_corners=True)                                                       # (3, C, N, 1)
    return (values[0] * values[1] * values[2])[..., 0].t()


def plane_tv(planes: torch.Tensor) -> torch.Tensor:
    """Total variation of planes ``(..., H, W)``: the mean squared difference of vertically neighbouring texels plus
    that of horizontally neighbouring ones (K-Planes' ``compute_plane_tv`` up to its factor 2)."""
    rows = (planes[..., 1:, :] - planes[..., :-1, :]).square().mean()
    cols = (planes[..., :, 1:] - planes[..., :, :-1]).square().mean()
    return rows + cols


def time_smoothness(planes: torch.Tensor) -> torch.Tensor:
    """Mean squared second difference along t (rows, dim -2) of space-time planes ``(..., T, R)``, T >= 3: zero for
    features linear in time, so it penalises acceleration, not motion."""
    if planes.shape[-2] < 3:
        raise ValueError(f"time smoothness needs >= 3 time texels, got planes of shape {tuple(planes.shape)}")
    first = planes[..., 1:, :] - planes[..., :-1, :]
    return (first[..., 1:, :] - first[..., :-1, :]).square().mean()


def time_sparsity(planes: torch.Tensor) -> torch.Tensor:
    """Mean |1 - Q| of space-time planes: 0 where the field is the same at every time (the planes' start)."""
    return (1.0 - planes).abs().mean()


class SpaceTimePlanes(nn.Module):
    """The six planes per scale of (x, t): ``features(x (N, 3), t (N, 1)) -> (N, C * len(resolutions))``, fp32.
    ``resolutions``: space texels per side, one scale each; ``time_resolution``: texels along t (every scale);
    ``channels``: features per plane and scale; ``bound``: the box [-b, b]^3 the planes span."""

    def __init__(self, resolutions: tuple[int, ...], time_resolution: int, channels: int, bound: float,
                 tv_weight: float = 0.0, time_smooth_weight: float = 0.0, time_l1_weight: float = 0.0):
        super().__init__()
        resolutions = tuple(int(r) for r in resolutions)
        if not resolutions or min(resolutions) < 2:
            raise ValueError(f"resolutions must be one or more plane sides >= 2, got {resolutions}")
        if time_resolution < 3:
            raise ValueError(f"time_resolution must be >= 3 (time smoothness is a second difference), got "
                             f"{time_resolution}")
        if channels < 1 or not bound > 0:
            raise ValueError(f"need channels >= 1 and bound > 0; got channels={channels}, bound={bound}")
        weights = {"tv_weight": tv_weight, "time_smooth_weight": time_smooth_weight, "time_l1_weight": time_l1_weight}
        bad = {k: w for k, w in weights.items() if not w >= 0}
        if bad:
            raise ValueError(f"regulariser weights must be >= 0, got {bad}")
        self.resolutions, self.time_resolution = resolutions, int(time_resolution)
        self.channels, self.bound = int(channels), float(bound)
        self.tv_weight, self.time_smooth_weight, self.time_l1_weight = (float(w) for w in weights.values())
        self.space = nn.ParameterList(nn.Parameter(torch.empty(3, channels, r, r).uniform_(0.1, 0.5))
                                      for r in resolutions)
        self.time = nn.ParameterList(nn.Parameter(torch.ones(3, channels, self.time_resolution, r))
                                     for r in resolutions)

    @property
    def out_dim(self) -> int:
        return self.channels * len(self.resolutions)

    def features(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        with fp32_region(x), phase("encode"):
            u, v = x.float() / self.bound, 2.0 * t.float() - 1.0
            return torch.cat([sample_planes(p, u) * sample_time_planes(q, u, v)
                              for p, q in zip(self.space, self.time)], dim=-1)

    def regularisation(self) -> dict[str, torch.Tensor]:
        """Each regulariser summed over the scales (unweighted)."""
        return {"tv": sum(plane_tv(p) for p in self.space),
                "time_smoothness": sum(time_smoothness(q) for q in self.time),
                "time_sparsity": sum(time_sparsity(q) for q in self.time)}

    def penalty(self) -> torch.Tensor | None:
        """The weighted sum of :meth:`regularisation`, or None when every weight is 0."""
        if not (self.tv_weight or self.time_smooth_weight or self.time_l1_weight):
            return None
        r = self.regularisation()
        return (self.tv_weight * r["tv"] + self.time_smooth_weight * r["time_smoothness"]
                + self.time_l1_weight * r["time_sparsity"])


def _time_column(name: str, t: torch.Tensor | None, n: int) -> torch.Tensor:
    if t is None:
        raise ValueError(f"a {name} field needs t (N, 1); got t=None")
    return flatten_points("t", t, 1, n)


class SpaceTimePlanesField(PlaneDecoder):
    """``kplanes``: ``field(x (N, 3), d (N, 3) unit, t (N, 1)) -> (rgb (N, 3), sigma (N,))``: the space-time
    features decoded as ``planes`` decodes its planes' (:class:`PlaneDecoder`)."""

    uses_time = True

    def __init__(self, resolutions: tuple[int, ...] = (32, 64, 128), time_resolution: int = 25, channels: int = 16,
                 depth: int = 2, width: int = 64, dir_freqs: int = 4, bound: float = 1.5, tv_weight: float = 0.0,
                 time_smooth_weight: float = 0.0, time_l1_weight: float = 0.0, inplace_relu: bool = True):
        super().__init__()
        self.planes = SpaceTimePlanes(resolutions, time_resolution, channels, bound, tv_weight, time_smooth_weight,
                                      time_l1_weight)
        self.build_decoder(self.planes.out_dim, depth, width, dir_freqs, inplace_relu)
        self.penalty: torch.Tensor | None = None

    def geometry(self, x: torch.Tensor, t: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(sigma (N,), geometry features (N, GEOMETRY_FEATURES)) of points x (N, 3) at times t (N, 1)."""
        x = flatten_points("x", x, 3)
        return self.decode_density(self.planes.features(x, _time_column("kplanes", t, x.shape[0])))

    def density(self, x: torch.Tensor, t: torch.Tensor | None = None) -> torch.Tensor:
        """sigma (N,) alone, without the colour MLP (occupancy-grid updates)."""
        return self.geometry(x, t)[0]

    def forward(self, x: torch.Tensor, d: torch.Tensor | None = None, t: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor]:
        lead = x.shape[:-1]
        sigma, geometry = self.geometry(x, t)
        rgb = self.colour(geometry, d)
        self.penalty = self.planes.penalty() if self.training else None
        return rgb.reshape(*lead, 3), sigma.reshape(lead)


class PlanesDeformField(nn.Module):
    """``planes_deform``: ``dx = MLP(space-time features of (x, t))`` (``deform_depth`` x ``deform_width``, its head
    zero-initialised so training starts from a static field), then a static :class:`TriPlaneField` at x + dx; dx is
    exactly 0 at t = 0, as D-NeRF's, so the canonical field is the scene at t = 0. ``deformation(x, t)`` returns dx
    for the delta map. The regularisers act on the deformation's planes."""

    uses_time = True

    def __init__(self, canonical: TriPlaneField, resolutions: tuple[int, ...] = (16, 32), time_resolution: int = 25,
                 channels: int = 8, deform_depth: int = 1, deform_width: int = 64, tv_weight: float = 0.0,
                 time_smooth_weight: float = 0.0, time_l1_weight: float = 0.0, inplace_relu: bool = True):
        super().__init__()
        if canonical.uses_time:
            raise ValueError("the canonical field of planes_deform must be static")
        self.canonical = canonical
        self.uses_directions = canonical.uses_directions
        self.planes = SpaceTimePlanes(resolutions, time_resolution, channels, canonical.bound, tv_weight,
                                      time_smooth_weight, time_l1_weight)
        self.deform = MLP(self.planes.out_dim, 3, deform_depth, deform_width, (), out_activation="none",
                          inplace_relu=inplace_relu)
        nn.init.zeros_(self.deform.head.weight)
        nn.init.zeros_(self.deform.head.bias)
        self.penalty: torch.Tensor | None = None

    def deformation(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """dx (..., 3) fp32 for points x (..., 3) at times t (..., 1); exactly 0 where t == 0."""
        lead = x.shape[:-1]
        x = flatten_points("x", x, 3)
        t = _time_column("planes_deform", t, x.shape[0])
        features = self.planes.features(x, t)
        with phase("mlp"):
            raw = self.deform(features).float()
        return torch.where(t == 0, torch.zeros_like(raw), raw).reshape(*lead, 3)

    def forward(self, x: torch.Tensor, d: torch.Tensor | None = None, t: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor]:
        dx = self.deformation(x, t)
        self.penalty = self.planes.penalty() if self.training else None
        return self.canonical(x.float() + dx, d, None)

    def geometry(self, x: torch.Tensor, t: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """The canonical field's (sigma, geometry features) at x + dx(x, t)."""
        return self.canonical.geometry(x.float() + self.deformation(x, t))

    def colour(self, geometry: torch.Tensor, d: torch.Tensor | None) -> torch.Tensor:
        return self.canonical.colour(geometry, d)

    def density(self, x: torch.Tensor, t: torch.Tensor | None = None) -> torch.Tensor:
        """sigma (N,) of the canonical field at x + dx(x, t), without the colour MLP."""
        return self.geometry(x, t)[0]


__all__ = ["PlanesDeformField", "SpaceTimePlanes", "SpaceTimePlanesField", "plane_tv", "sample_time_planes",
           "time_smoothness", "time_sparsity"]

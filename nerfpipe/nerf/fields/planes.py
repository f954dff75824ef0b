"""A factorised static field in the style of K-Planes (Fridovich-Keil et al. 2023), beyond the report: features of x
are read from three learned 2D planes (xy, xz, yz) at a few resolutions instead of being computed by a deep MLP
from PE(x), so a training step costs a few table look-ups and two small MLPs. On a CPU this reaches a given PSNR in
a fraction of the steps of the 5D NeRF (README, Speed).

    point x in the box [-b, b]^3 -> u = x / b in [-1, 1]^3
    per scale r: f_r(u) = P_xy(u_x, u_y) * P_xz(u_x, u_z) * P_yz(u_y, u_z)   (bilinear, C channels; Hadamard product)
    [f_r for each r] -> Linear -> ReLU -> Linear -> (sigma = exp(h_0 - 1), geometry features h_1..)
    [geometry features, PE(d)] -> ``depth`` x ``width`` ReLU -> 3 -> sigmoid

The planes start uniform in [0.1, 0.5] as K-Planes', so the product starts small and positive everywhere.
"""
from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from nerfpipe.core.profiling import phase
from nerfpipe.nerf.checks import check_tensor
from nerfpipe.nerf.encoding import REFERENCE_BASE, PositionalEncoding
from nerfpipe.nerf.fields.nerf import encode_directions, flatten_points, fp32_region
from nerfpipe.nerf.mlp import MLP

PLANE_AXES = ((0, 1), (0, 2), (1, 2))   # xy, xz, yz
GEOMETRY_FEATURES = 15
DENSITY_BIAS = 1.0                      # sigma = exp(h - 1): a fresh field is nearly empty (sigma ~ 0.37)


class TruncExp(torch.autograd.Function):
    """exp(x) whose gradient uses exp(min(x, 15)): a large raw density cannot blow the step up (Instant-NGP)."""

    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        ctx.save_for_backward(x)
        return torch.exp(x)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        (x,) = ctx.saved_tensors
        return grad * torch.exp(x.clamp(max=15.0))


def sample_planes(planes: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
    """Bilinear look-up of three planes ``(3, C, R, R)`` at points ``u (N, 3)`` in [-1, 1] (clamped), multiplied
    across the planes -> ``(N, C)``. Plane k is indexed by the coordinate pair ``PLANE_AXES[k]`` = (a, b): u_a runs
    along the last axis (columns), u_b along rows; -1 and 1 are the centres of the first and last texels."""
    if planes.dim() != 4 or planes.shape[0] != 3 or planes.shape[2] != planes.shape[3]:
        raise ValueError(f"planes has shape {tuple(planes.shape)}: expected (3, C, R, R)")
    check_tensor("u", u, last_dim=3)
    u = u.reshape(-1, 3).clamp(-1.0, 1.0)
    grid = torch.stack([u[:, [a, b]] for a, b in PLANE_AXES])[:, :, None, :]   # (3, N, 1, 2)
    values = F.grid_sample(planes, grid.to(planes.dtype), mode="bilinear", padding_mode="border",
                           align_corners=True)                                   # (3, C, N, 1)
    return (values[0] * values[1] * values[2])[..., 0].t()


class PlaneDecoder(nn.Module):
    """Decodes plane features as K-Planes' hybrid model: a density MLP (one hidden layer of ``width``) gives sigma and
    geometry features, a colour MLP (``depth`` x ``width``) maps them and PE(d) to rgb. A subclass makes its planes,
    then calls :meth:`build_decoder` (so the planes draw their initial values first)."""

    uses_directions = True

    def build_decoder(self, in_dim: int, depth: int, width: int, dir_freqs: int, inplace_relu: bool) -> None:
        if depth < 1 or width < 1:
            raise ValueError(f"need depth, width >= 1; got depth={depth}, width={width}")
        self.density_net = MLP(in_dim, 1 + GEOMETRY_FEATURES, 1, width, inplace_relu=inplace_relu)
        self.dir_enc = PositionalEncoding(3, dir_freqs, True, REFERENCE_BASE)
        self.colour_net = MLP(GEOMETRY_FEATURES + self.dir_enc.out_dim, 3, depth, width, (), inplace_relu=inplace_relu)

    def decode_density(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(sigma (N,) fp32, geometry features (N, GEOMETRY_FEATURES)) of plane features (N, in_dim)."""
        with phase("mlp"):
            h = self.density_net(features)
        return TruncExp.apply(h[:, 0].float() - DENSITY_BIAS), h[:, 1:]

    def colour(self, geometry: torch.Tensor, d: torch.Tensor | None) -> torch.Tensor:
        """rgb (N, 3) in [0, 1], fp32, of geometry features (N, GEOMETRY_FEATURES) seen along unit directions d."""
        enc_d = encode_directions(self.dir_enc, d, geometry.shape[0])
        with phase("mlp"):
            return torch.sigmoid(self.colour_net(torch.cat([geometry, enc_d.to(geometry.dtype)], dim=-1)).float())


class TriPlaneField(PlaneDecoder):
    """``field(x (N, 3), d (N, 3) unit, t=None) -> (rgb (N, 3) in [0, 1], sigma (N,) >= 0)``, fp32 whatever the
    autocast (the look-ups run in fp32, the MLPs under it). ``resolutions``: texels per plane side, one scale each;
    ``channels``: features per plane and scale; ``depth`` x ``width``: the colour MLP's hidden layers (the density
    MLP has one hidden layer of ``width``); ``bound``: the box [-b, b]^3 the planes span."""

    uses_time = False

    def __init__(self, resolutions: tuple[int, ...] = (64, 128, 256), channels: int = 16, depth: int = 2,
                 width: int = 64, dir_freqs: int = 4, bound: float = 1.5, inplace_relu: bool = True):
        super().__init__()
        resolutions = tuple(int(r) for r in resolutions)
        if not resolutions or min(resolutions) < 2:
            raise ValueError(f"resolutions must be one or more plane sides >= 2, got {resolutions}")
        if channels < 1 or depth < 1 or width < 1 or not bound > 0:
            raise ValueError(f"need channels, depth, width >= 1 and bound > 0; got channels={channels}, "
                             f"depth={depth}, width={width}, bound={bound}")
        self.resolutions, self.channels, self.bound = resolutions, int(channels), float(bound)
        self.planes = nn.ParameterList(nn.Parameter(torch.empty(3, channels, r, r).uniform_(0.1, 0.5))
                                       for r in resolutions)
        self.build_decoder(channels * len(resolutions), depth, width, dir_freqs, inplace_relu)

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """The concatenated plane features ``(N, C * len(resolutions))`` of points x (N, 3)."""
        with fp32_region(x), phase("encode"):
            u = x / self.bound
            return torch.cat([sample_planes(p, u) for p in self.planes], dim=-1)

    def geometry(self, x: torch.Tensor, t: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(sigma (N,), geometry features (N, GEOMETRY_FEATURES)) of points x (N, 3)."""
        return self.decode_density(self.features(flatten_points("x", x, 3)))

    def density(self, x: torch.Tensor, t: torch.Tensor | None = None) -> torch.Tensor:
        """sigma (N,) alone, without the colour MLP (occupancy-grid updates)."""
        return self.geometry(x)[0]

    def forward(self, x: torch.Tensor, d: torch.Tensor | None = None, t: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor]:
        lead = x.shape[:-1]
        sigma, geometry = self.geometry(x)
        return self.colour(geometry, d).reshape(*lead, 3), sigma.reshape(lead)


__all__ = ["PLANE_AXES", "PlaneDecoder", "TriPlaneField", "TruncExp", "sample_planes"]

"""NeRF positional encoding: gamma(x) = [x, sin(2^0 b x), cos(2^0 b x), ..., sin(2^(L-1) b x), cos(2^(L-1) b x)].

The paper writes b = pi (on inputs normalised to [-1, 1]); the reference codes (nerf-pytorch, official D-NeRF) use
b = 1 on raw world coordinates, which is what their published numbers come from. The 3D fields use ``REFERENCE_BASE``;
the 2D fit keeps the paper's pi on pixel centres in [-1, 1] (``nerfpipe.fit2d.pixel_coordinates``).
"""
from __future__ import annotations

import math

import torch
from torch import nn

from nerfpipe.nerf.checks import check_tensor

PAPER_BASE = math.pi
REFERENCE_BASE = 1.0


def encoded_dim(in_dim: int, num_freqs: int, include_input: bool = True) -> int:
    return in_dim * (int(include_input) + 2 * num_freqs)


def positional_encoding(x: torch.Tensor, num_freqs: int, include_input: bool = True, base: float = PAPER_BASE
                        ) -> torch.Tensor:
    """Encode ``x`` (..., D) to (..., D*(include_input + 2L)); per frequency k the block is [sin(2^k b x), cos(2^k b x)].

    ``include_input=False`` drops the identity term: the report counts 60 = 3*2*10 dims for xyz and 24 for directions.
    """
    check_tensor("x", x, min_ndim=1)
    if num_freqs < 0:
        raise ValueError(f"num_freqs must be >= 0, got {num_freqs}")
    if not base > 0:
        raise ValueError(f"base must be > 0, got {base}")
    parts = [x] if include_input else []
    if num_freqs > 0:
        freqs = (2.0 ** torch.arange(num_freqs, device=x.device, dtype=torch.float32)) * base
        scaled = x.float()[..., None, :] * freqs[:, None]                   # (..., L, D)
        sincos = torch.stack([torch.sin(scaled), torch.cos(scaled)], dim=-2)  # (..., L, 2, D)
        parts.append(sincos.flatten(-3).to(x.dtype))
    if not parts:
        raise ValueError("an encoding with no frequencies and no identity term has no output")
    return torch.cat(parts, dim=-1)


class PositionalEncoding(nn.Module):
    """Module form; ``num_freqs=None`` means no encoding at all (raw input, for the no-PE ablations)."""

    def __init__(self, in_dim: int, num_freqs: int | None, include_input: bool = True, base: float = PAPER_BASE):
        super().__init__()
        self.in_dim, self.num_freqs, self.include_input, self.base = in_dim, num_freqs, include_input, base
        self.out_dim = in_dim if num_freqs is None else encoded_dim(in_dim, num_freqs, include_input)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        check_tensor("x", x, last_dim=self.in_dim)
        if self.num_freqs is None:
            return x
        return positional_encoding(x, self.num_freqs, self.include_input, self.base)

    def extra_repr(self) -> str:
        return f"in_dim={self.in_dim}, num_freqs={self.num_freqs}, include_input={self.include_input}, base={self.base:g}, out_dim={self.out_dim}"

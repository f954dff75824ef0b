"""The NeRF network (Mildenhall et al. 2020, Fig. 7), optionally with time as an extra input (T-NeRF)."""
from __future__ import annotations

from typing import Literal

import torch
from torch import nn

from nerfpipe.core.profiling import phase
from nerfpipe.nerf.checks import check_tensor
from nerfpipe.nerf.encoding import REFERENCE_BASE, PositionalEncoding
from nerfpipe.nerf.mlp import MLP

SigmaActivation = Literal["relu", "softplus"]


def fp32_region(x: torch.Tensor):
    """Turn autocast off: positional encodings need fp32 (bf16 has 8 mantissa bits; sin(2^9 pi x) would be noise)."""
    return torch.autocast(device_type=x.device.type, enabled=False)


def flatten_points(name: str, x: torch.Tensor, dim: int, n: int | None = None) -> torch.Tensor:
    check_tensor(name, x, last_dim=dim)
    flat = x.reshape(-1, dim)
    if n is not None and flat.shape[0] != n:
        raise ValueError(f"{name} has shape {tuple(x.shape)}: expected the same leading shape as x ({n} points)")
    return flat.float()


def encode_directions(encoder: nn.Module, d: torch.Tensor | None, n: int) -> torch.Tensor:
    """``encoder`` (PE) of the unit view directions d (n, 3), in fp32 whatever the autocast; the error a field that
    uses view directions raises when it gets none."""
    if d is None:
        raise ValueError("this field uses view directions (uses_directions=True) but got d=None")
    d = flatten_points("d", d, 3, n)
    with fp32_region(d), phase("encode"):
        return encoder(d)


class NeRFField(nn.Module):
    """PE(x) [+ PE(t)] -> ``depth`` x ``width`` ReLU trunk with ``skips`` (the input joins the output of those
    layers, as nerf-pytorch) -> sigma head and a feature layer; [feature, PE(d)] -> width//2 ReLU -> 3 -> sigmoid.

    ``field(x (N, 3), d (N, 3) unit or None, t (N, 1) or None) -> (rgb (N, 3) in [0, 1], sigma (N,) >= 0)``, fp32
    whatever the autocast. Leading dims other than N are accepted and kept. ``xyz_freqs``/``dir_freqs`` None: raw
    input, no encoding. ``use_directions=False``: the colour branch gets the feature only (view-independent).
    ``time_freqs`` None: static; an int (0 = raw t) makes t an extra trunk input, so the skip sees [PE(x), PE(t)].
    """

    def __init__(self, depth: int = 8, width: int = 256, skips: tuple[int, ...] = (4,), xyz_freqs: int | None = 10,
                 dir_freqs: int | None = 4, use_directions: bool = True, time_freqs: int | None = None,
                 include_input: bool = True, sigma_activation: SigmaActivation = "relu",
                 inplace_relu: bool = True):
        super().__init__()
        if width < 2:
            raise ValueError(f"width must be >= 2 (the colour branch has width // 2 units), got {width}")
        if sigma_activation not in ("relu", "softplus"):
            raise ValueError(f"sigma_activation must be 'relu' or 'softplus', got {sigma_activation!r}")
        self.uses_directions = bool(use_directions)
        self.uses_time = time_freqs is not None
        self.sigma_activation = sigma_activation
        self.xyz_enc = PositionalEncoding(3, xyz_freqs, include_input, REFERENCE_BASE)
        self.time_enc = PositionalEncoding(1, time_freqs, include_input, REFERENCE_BASE) if self.uses_time else None
        self.dir_enc = PositionalEncoding(3, dir_freqs, include_input, REFERENCE_BASE) if self.uses_directions else None
        in_dim = self.xyz_enc.out_dim + (self.time_enc.out_dim if self.time_enc is not None else 0)
        dir_dim = self.dir_enc.out_dim if self.dir_enc is not None else 0
        self.in_dim, self.dir_dim = in_dim, dir_dim
        self.trunk = MLP(in_dim, None, depth, width, tuple(skips), inplace_relu=inplace_relu)
        self.sigma_head = nn.Linear(width, 1)
        self.feature = nn.Linear(width, width)          # no activation before the concat, as in NeRF / nerf-pytorch
        self.rgb_hidden = nn.Linear(width + dir_dim, width // 2)
        self.rgb_out = nn.Linear(width // 2, 3)

    def encode_inputs(self, x: torch.Tensor, t: torch.Tensor | None) -> torch.Tensor:
        with fp32_region(x), phase("encode"):
            h = self.xyz_enc(x)
            if self.time_enc is not None:
                h = torch.cat([h, self.time_enc(t)], dim=-1)
        return h

    def _sigma(self, h: torch.Tensor) -> torch.Tensor:
        raw_sigma = self.sigma_head(h).squeeze(-1).float()
        return torch.relu(raw_sigma) if self.sigma_activation == "relu" else nn.functional.softplus(raw_sigma)

    def _time(self, t: torch.Tensor | None, n: int) -> torch.Tensor | None:
        if not self.uses_time:
            return None
        if t is None:
            raise ValueError("this field uses time (uses_time=True) but got t=None; pass t (N, 1)")
        return flatten_points("t", t, 1, n)

    def geometry(self, x: torch.Tensor, t: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(sigma (N,), the trunk's output h (N, width)) of points x (N, 3): all but the colour branch."""
        x = flatten_points("x", x, 3)
        h = self.encode_inputs(x, self._time(t, x.shape[0]))
        with phase("mlp"):
            h = self.trunk(h)
            return self._sigma(h), h

    def colour(self, h: torch.Tensor, d: torch.Tensor | None) -> torch.Tensor:
        """rgb (N, 3) in [0, 1], fp32, of trunk outputs h (N, width) seen along unit directions d (N, 3)."""
        enc_d = encode_directions(self.dir_enc, d, h.shape[0]) if self.dir_enc is not None else None
        with phase("mlp"):
            feat = self.feature(h)
            if self.dir_enc is not None:
                feat = torch.cat([feat, enc_d.to(feat.dtype)], dim=-1)
            return torch.sigmoid(self.rgb_out(torch.relu(self.rgb_hidden(feat))).float())

    def density(self, x: torch.Tensor, t: torch.Tensor | None = None) -> torch.Tensor:
        """sigma (N,) alone: the trunk and the density head, without the colour branch (occupancy-grid updates)."""
        return self.geometry(x, t)[0]

    def forward(self, x: torch.Tensor, d: torch.Tensor | None = None, t: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor]:
        lead = x.shape[:-1]
        if self.uses_directions and d is None:
            raise ValueError("this field uses view directions (uses_directions=True) but got d=None")
        sigma, h = self.geometry(x, t)
        return self.colour(h, d).reshape(*lead, 3), sigma.reshape(lead)

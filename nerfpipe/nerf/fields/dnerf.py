"""D-NeRF (Pumarola et al. 2021): a deformation MLP maps (x, t) to the canonical space of a static NeRF."""
from __future__ import annotations

import torch
from torch import nn

from nerfpipe.core.profiling import phase
from nerfpipe.nerf.encoding import REFERENCE_BASE, PositionalEncoding
from nerfpipe.nerf.fields.nerf import NeRFField, flatten_points, fp32_region
from nerfpipe.nerf.mlp import MLP


class DNeRFField(nn.Module):
    """``Phi(PE(x), PE(t)) -> dx`` (linear head), then ``canonical(x + dx, d)``; dx == 0 exactly at t == 0.

    As the official D-NeRF code: the skip re-injects PE(x) only (not PE(t)) after the layers in ``deform_skips``.

    The zero at t = 0 is a ``torch.where`` on the fp32 time (as D-NeRF's ``zero_canonical``), so it is exact in any
    precision: the canonical frame is the scene at t = 0. ``deformation(x, t)`` returns dx (fp32) for the samplers.

    ``deform_l1`` > 0 (not in the report or the D-NeRF code) asks for sparse motion: after a forward in training
    mode, ``penalty`` is ``deform_l1`` times the mean |dx|_1 of the queried points at t > 0, which the trainer adds
    to the loss. Without it nothing keeps dx at 0 where nothing moves: the field can, for example, slide a periodic
    texture by a period at no cost, and a mask made from |dx| (report Sec. 6) then marks static parts too.

    ``deform_head_init="zero"`` (not in the D-NeRF code, whose head has torch's default init) zeroes the head's
    weights and bias, so training starts from dx = 0 at every t: a static NeRF whose motion is then learned. The
    head's gradient is not zero (its inputs are the hidden features), so the deformation leaves 0 at the first step.
    """

    uses_time = True

    def __init__(self, canonical: NeRFField, deform_depth: int = 8, deform_width: int = 256,
                 deform_skips: tuple[int, ...] = (4,), xyz_freqs: int | None = 10, time_freqs: int | None = 10,
                 include_input: bool = True, deform_l1: float = 0.0, deform_head_init: str = "uniform",
                 inplace_relu: bool = True):
        super().__init__()
        if deform_head_init not in ("uniform", "zero"):
            raise ValueError(f"deform_head_init: {deform_head_init!r}; allowed: 'uniform', 'zero'")
        self.deform_l1 = float(deform_l1)
        self.penalty: torch.Tensor | None = None
        if canonical.uses_time:
            raise ValueError("the canonical field of a D-NeRF must be static (time_freqs=None); got one that uses time")
        self.canonical = canonical
        self.uses_directions = canonical.uses_directions
        self.xyz_enc = PositionalEncoding(3, xyz_freqs, include_input, REFERENCE_BASE)
        self.time_enc = PositionalEncoding(1, time_freqs, include_input, REFERENCE_BASE)
        self.deform = MLP(self.xyz_enc.out_dim + self.time_enc.out_dim, 3, deform_depth, deform_width,
                          tuple(deform_skips), out_activation="none", skip_dim=self.xyz_enc.out_dim,
                          inplace_relu=inplace_relu)
        if deform_head_init == "zero":
            nn.init.zeros_(self.deform.head.weight)
            nn.init.zeros_(self.deform.head.bias)

    def deformation(self, x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """dx (..., 3) fp32 for points x (..., 3) at times t (..., 1); exactly 0 where t == 0."""
        lead = x.shape[:-1]
        x = flatten_points("x", x, 3)
        t = flatten_points("t", t, 1, x.shape[0])
        with fp32_region(x), phase("encode"):
            h = torch.cat([self.xyz_enc(x), self.time_enc(t)], dim=-1)
        with phase("mlp"):
            raw = self.deform(h).float()
        dx = torch.where(t == 0, torch.zeros_like(raw), raw)
        return dx.reshape(*lead, 3)

    def forward(self, x: torch.Tensor, d: torch.Tensor | None = None, t: torch.Tensor | None = None
                ) -> tuple[torch.Tensor, torch.Tensor]:
        if t is None:
            raise ValueError("a D-NeRF field needs t (N, 1); got t=None")
        dx = self.deformation(x, t)
        self.penalty = None
        if self.training and self.deform_l1 > 0:
            moving = (t.reshape(-1) != 0)          # t == 0 rows (the canonical frame, padding) have dx == 0 anyway
            if bool(moving.any()):
                self.penalty = self.deform_l1 * dx.reshape(-1, 3)[moving].abs().sum(dim=-1).mean()
        return self.canonical(x.float() + dx, d, None)

    def geometry(self, x: torch.Tensor, t: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """The canonical field's (sigma, trunk output) at x + dx(x, t)."""
        if t is None:
            raise ValueError("a D-NeRF field needs t (N, 1); got t=None")
        return self.canonical.geometry(x.float() + self.deformation(x, t), None)

    def colour(self, h: torch.Tensor, d: torch.Tensor | None) -> torch.Tensor:
        return self.canonical.colour(h, d)

    def density(self, x: torch.Tensor, t: torch.Tensor | None = None) -> torch.Tensor:
        """sigma (N,) of the canonical field at x + dx(x, t), without the colour branch."""
        return self.geometry(x, t)[0]

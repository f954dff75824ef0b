"""A configurable ReLU MLP: ``depth`` hidden layers of ``width`` units, optional skip connections, optional head."""
from __future__ import annotations

from typing import Literal

import torch
from torch import nn

from .checks import check_tensor

OutActivation = Literal["none", "sigmoid", "relu", "softplus"]
_ACTIVATIONS = {"none": nn.Identity, "sigmoid": nn.Sigmoid, "relu": nn.ReLU, "softplus": nn.Softplus}


class MLP(nn.Module):
    """``depth`` Linear+ReLU layers; at each index in ``skips`` the input is concatenated to that layer's input.

    NeRF's trunk is ``MLP(in, None, depth=8, width=256, skips=(4,))``: the fifth layer sees [h, gamma(x)].
    ``out_dim=None`` returns the last hidden features (a trunk); otherwise a final Linear and ``out_activation``.
    """

    def __init__(self, in_dim: int, out_dim: int | None, depth: int, width: int, skips: tuple[int, ...] = (),
                 out_activation: OutActivation = "none"):
        super().__init__()
        if depth < 1 or width < 1 or in_dim < 1:
            raise ValueError(f"MLP needs in_dim, depth and width >= 1, got in_dim={in_dim}, depth={depth}, width={width}")
        bad = [s for s in skips if not 0 < s < depth]
        if bad:
            raise ValueError(f"skip indices must lie in 1..{depth - 1}, got {bad}")
        if out_activation not in _ACTIVATIONS:
            raise ValueError(f"out_activation must be one of {sorted(_ACTIVATIONS)}, got {out_activation!r}")
        self.in_dim, self.width, self.skips = in_dim, width, tuple(skips)
        self.layers = nn.ModuleList(
            nn.Linear((in_dim if i == 0 else width) + (in_dim if i in self.skips else 0), width) for i in range(depth))
        self.head = None if out_dim is None else nn.Linear(width, out_dim)
        self.out_activation = _ACTIVATIONS[out_activation]()
        self.out_dim = width if out_dim is None else out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        check_tensor("x", x, last_dim=self.in_dim)
        h = x
        for i, layer in enumerate(self.layers):
            if i in self.skips:
                h = torch.cat([h, x], dim=-1)
            h = torch.relu(layer(h))
        if self.head is None:
            return h
        return self.out_activation(self.head(h))


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())

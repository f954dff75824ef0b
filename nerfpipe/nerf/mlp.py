"""A configurable ReLU MLP: ``depth`` hidden layers of ``width`` units, optional skip connections, optional head."""
from __future__ import annotations

from typing import Literal

import torch
from torch import nn

from nerfpipe.nerf.checks import check_tensor

OutActivation = Literal["none", "sigmoid", "relu", "softplus"]
_ACTIVATIONS = {"none": nn.Identity, "sigmoid": nn.Sigmoid, "relu": nn.ReLU, "softplus": nn.Softplus}


class MLP(nn.Module):
    """``depth`` Linear+ReLU layers; after each layer index in ``skips`` the input joins the activation.

    As nerf-pytorch: ``skips=(4,)`` concatenates ``[input, h]`` after the fifth layer (index 4), so the sixth
    linear layer has ``in_features = width + skip_dim``. ``skip_dim`` (default: all of the input) takes only the
    first ``skip_dim`` input features: D-NeRF's deformation net re-injects PE(x) but not PE(t).
    ``out_dim=None`` returns the last hidden features (a trunk); otherwise a final Linear and ``out_activation``.
    ``inplace_relu``: ReLU in place on each linear layer's fresh output: the same numbers, one allocation and one
    pass over memory less per layer (a 4x128 field's training step on 13k points: 29.5 -> 25.9 ms; bench/levers.py).
    """

    def __init__(self, in_dim: int, out_dim: int | None, depth: int, width: int, skips: tuple[int, ...] = (),
                 out_activation: OutActivation = "none", skip_dim: int | None = None, inplace_relu: bool = True):
        super().__init__()
        if depth < 1 or width < 1 or in_dim < 1:
            raise ValueError(f"MLP needs in_dim, depth and width >= 1, got in_dim={in_dim}, depth={depth}, width={width}")
        bad = [s for s in skips if not 0 <= s < depth - 1]
        if bad:
            raise ValueError(f"skip indices must lie in 0..{depth - 2} (a skip after layer s feeds layer s + 1), "
                             f"got {bad} for depth {depth}")
        if out_activation not in _ACTIVATIONS:
            raise ValueError(f"out_activation must be one of {sorted(_ACTIVATIONS)}, got {out_activation!r}")
        skip_dim = in_dim if skip_dim is None else skip_dim
        if not 0 < skip_dim <= in_dim:
            raise ValueError(f"skip_dim must lie in 1..{in_dim}, got {skip_dim}")
        self.in_dim, self.width, self.skips, self.skip_dim = in_dim, width, tuple(skips), skip_dim
        self.relu = torch.relu_ if inplace_relu else torch.relu
        self.layers = nn.ModuleList(
            nn.Linear(in_dim if i == 0 else width + (skip_dim if i - 1 in self.skips else 0), width)
            for i in range(depth))
        self.head = None if out_dim is None else nn.Linear(width, out_dim)
        self.out_activation = _ACTIVATIONS[out_activation]()
        self.out_dim = width if out_dim is None else out_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        check_tensor("x", x, last_dim=self.in_dim)
        h = x
        for i, layer in enumerate(self.layers):
            h = self.relu(layer(h))
            if i in self.skips:
                h = torch.cat([x[..., :self.skip_dim].to(h.dtype), h], dim=-1)
        if self.head is None:
            return h
        return self.out_activation(self.head(h))


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())

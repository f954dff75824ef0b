"""Configs of the 2D fit (report Sec. 2, Table 1): ``data.image``, ``ablate2d``."""
from __future__ import annotations

from dataclasses import dataclass

from nerfpipe.core.params import Precision, spec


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
    precision: Precision = "auto"
    log_every: int = spec(10, lo=1)

"""Procedural textures evaluated at a primitive's surface coordinates ``uv`` (N, 2), in scene units.

Every texture is a pure function of uv, so tests can recompute the expected albedo of a hit point.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Color = tuple[float, float, float]


def _mix(c0: Color, c1: Color, w: np.ndarray) -> np.ndarray:
    c0a, c1a = np.asarray(c0, dtype=np.float64), np.asarray(c1, dtype=np.float64)
    return c0a + (c1a - c0a) * w[:, None]


@dataclass(frozen=True)
class Solid:
    color: Color

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.color, dtype=np.float64), (uv.shape[0], 3)).copy()


@dataclass(frozen=True)
class Checker:
    """Squares of side ``size``: color1 where floor(u/size) + floor(v/size) is odd, color0 where even."""
    color0: Color
    color1: Color
    size: float

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        parity = (np.floor(uv[:, 0] / self.size) + np.floor(uv[:, 1] / self.size)) % 2
        return _mix(self.color0, self.color1, parity)


@dataclass(frozen=True)
class Stripes:
    """Bands of width ``period/2`` across coordinate ``axis`` (0: u, 1: v)."""
    color0: Color
    color1: Color
    period: float
    axis: int = 0

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        band = np.floor(uv[:, self.axis] / (0.5 * self.period)) % 2
        return _mix(self.color0, self.color1, band)


def _hash01(ix: np.ndarray, iy: np.ndarray, seed: int) -> np.ndarray:
    """Deterministic integer-lattice hash to [0, 1) (no RNG state, so the texture is a pure function)."""
    h = (ix.astype(np.int64) * 73856093) ^ (iy.astype(np.int64) * 19349663) ^ (seed * 83492791 + 12345)
    h = h.astype(np.uint64) & np.uint64(0xFFFFFFFF)
    h = (h ^ (h >> np.uint64(16))) * np.uint64(0x45D9F3B) & np.uint64(0xFFFFFFFF)
    h = (h ^ (h >> np.uint64(16))) * np.uint64(0x45D9F3B) & np.uint64(0xFFFFFFFF)
    h = h ^ (h >> np.uint64(16))
    return h.astype(np.float64) / 4294967296.0


def value_noise(uv: np.ndarray, scale: float, seed: int = 0) -> np.ndarray:
    """Smooth value noise in [0, 1] with lattice spacing ``scale`` (bilinear with smoothstep weights)."""
    x, y = uv[:, 0] / scale, uv[:, 1] / scale
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    sx, sy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    v00, v10 = _hash01(x0, y0, seed), _hash01(x0 + 1, y0, seed)
    v01, v11 = _hash01(x0, y0 + 1, seed), _hash01(x0 + 1, y0 + 1, seed)
    return (v00 * (1 - sx) + v10 * sx) * (1 - sy) + (v01 * (1 - sx) + v11 * sx) * sy


@dataclass(frozen=True)
class Noise:
    """Value noise summed over several lattice scales (fine detail plus large blotches)."""
    color0: Color
    color1: Color
    scales: tuple[float, ...] = (0.3, 0.08, 0.02)
    weights: tuple[float, ...] = (0.5, 0.3, 0.2)
    seed: int = 0

    def __call__(self, uv: np.ndarray) -> np.ndarray:
        n = sum(w * value_noise(uv, s, self.seed + k) for k, (s, w) in enumerate(zip(self.scales, self.weights)))
        return _mix(self.color0, self.color1, n / sum(self.weights))


Texture = Solid | Checker | Stripes | Noise

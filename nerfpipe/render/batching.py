"""Network queries in a few fixed batch sizes.

The occupancy grid keeps a different number of samples every step, and oneDNN builds (JIT-compiles) a kernel for
every new matmul shape: measured here, a 4x128 field's training step on ~13k points took 25 ms at a fixed size and
50 ms when the size changed every step. Padding the rows to a bucket (at most 1/16 more rows) lets a run reuse a
few hundred kernels; the padded rows are zeros whose outputs are dropped, so they take no part in the loss.
"""
from __future__ import annotations

import math

import torch

MIN_BUCKET = 256
ENABLED = True          # bench/levers.py turns it off to measure what it buys


def padded_rows(n: int) -> int:
    """The bucket of ``n`` rows: ``n`` rounded up to a multiple of 2^(ceil(log2 n) - 4), at least 256."""
    if n <= MIN_BUCKET:
        return MIN_BUCKET if n > 0 else 0
    step = max(MIN_BUCKET, 2 ** (math.ceil(math.log2(n)) - 4))
    return -(-n // step) * step


def _pad(x: torch.Tensor | None, rows: int) -> torch.Tensor | None:
    if x is None or x.shape[0] == rows:
        return x
    return torch.cat([x, x.new_zeros((rows - x.shape[0], *x.shape[1:]))])


def call_padded(field, x: torch.Tensor, d: torch.Tensor | None, t: torch.Tensor | None):
    """``field(x, d, t)`` evaluated on the rows padded to their bucket; returns the first ``len(x)`` outputs."""
    n = x.shape[0]
    rows = padded_rows(n) if ENABLED else n
    rgb, sigma = field(_pad(x, rows), _pad(d, rows), _pad(t, rows))
    return None if rgb is None else rgb[:n], sigma[:n]

"""Network queries in a few fixed batch sizes, and in bounded slices when no gradient is kept.

The occupancy grid keeps a different number of samples every step, and oneDNN builds (JIT-compiles) a kernel for
every new matmul shape: measured here, a 4x128 field's training step on ~13k points took 25 ms at a fixed size and
50 ms when the size changed every step. Padding the rows to a bucket (at most 1/16 more rows) lets a run reuse a
few hundred kernels; the padded rows are zeros whose outputs are dropped, so they take no part in the loss.

A render chunk of rays can hold many more points than a training batch (8192 rays x 96 samples = 786k points where
the grid is still dense or the model has collapsed): without autograd the field sees at most ``MAX_QUERY_ROWS``
points per call, so the activations, not the chunk, bound the memory (a 4x128 layer: 67 MB per slice).
"""
from __future__ import annotations

import math

import torch

MIN_BUCKET = 256
MAX_QUERY_ROWS = 1 << 17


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


def _padded_call(fn, inputs: tuple[torch.Tensor | None, ...], pad: bool) -> tuple[torch.Tensor | None, ...]:
    """``fn(*inputs)`` with the rows padded to their bucket; the outputs (None passes through) cut back."""
    n = inputs[0].shape[0]
    rows = padded_rows(n) if pad else n
    return tuple(None if r is None else r[:n] for r in fn(*(_pad(v, rows) for v in inputs)))


def query_rows(fn, *inputs: torch.Tensor | None, pad: bool = True) -> tuple[torch.Tensor | None, ...]:
    """``fn(*inputs) -> tuple of (rows, ...) tensors (or None)``, each call padded to its bucket; without autograd
    over the rows in slices of at most ``MAX_QUERY_ROWS``, the outputs concatenated."""
    n = inputs[0].shape[0]
    if torch.is_grad_enabled() or n <= MAX_QUERY_ROWS:
        return _padded_call(fn, inputs, pad)
    parts = [_padded_call(fn, tuple(None if v is None else v[i:i + MAX_QUERY_ROWS] for v in inputs), pad)
             for i in range(0, n, MAX_QUERY_ROWS)]
    return tuple(None if p[0] is None else torch.cat(p) for p in zip(*parts))


def query_field(field, x: torch.Tensor, d: torch.Tensor | None, t: torch.Tensor | None, *, pad: bool = True):
    """``field(x, d, t)`` -> (rgb | None, sigma) for the rows of ``x`` through :func:`query_rows`; ``pad``: each
    call's rows padded to their bucket (bench/levers.py measures what that buys)."""
    return query_rows(field, x, d, t, pad=pad)

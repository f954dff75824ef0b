"""Named phases of a training step (``with phase("mlp"): ...``): a ``torch.profiler`` label always, and wall-clock
totals per phase while :func:`collect` is active (bench/profile_step.py). Only the outermost phase is timed (the
encodings and networks inside a grid update count as the update). On the CPU every op is synchronous, so the wall
time inside a phase is its cost; on CUDA it would need a synchronise, so only the CPU is timed this way."""
from __future__ import annotations

import contextlib
import time
from collections import defaultdict
from typing import Iterator

from torch.profiler import record_function

_totals: dict[str, float] | None = None
_depth = 0


@contextlib.contextmanager
def phase(name: str) -> Iterator[None]:
    global _depth
    if _totals is None or _depth:
        with record_function(name):
            yield
        return
    _depth += 1
    t0 = time.perf_counter()
    try:
        with record_function(name):
            yield
    finally:
        _totals[name] += time.perf_counter() - t0
        _depth -= 1


@contextlib.contextmanager
def collect() -> Iterator[dict[str, float]]:
    """Seconds spent in each (outermost) phase while the block runs."""
    global _totals
    saved, _totals = _totals, defaultdict(float)
    try:
        yield _totals
    finally:
        _totals = saved

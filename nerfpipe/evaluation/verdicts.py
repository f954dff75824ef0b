"""Verdicts on the report's claims against the spread over seeds, with one rule for all of them.

A claim "A is better than B" is judged on the per-seed differences A - B (paired by seed: both runs of a seed share
their seed, and fine-tuning runs their start checkpoint). With mean difference m over n seeds and standard error
se = (sample std of the differences) / sqrt(n):

- **holds** when m is in the claimed direction, |m| >= 2 se and |m| >= the metric's floor;
- **does not hold** when m is in the other direction by as much;
- **within noise** otherwise (also whenever only one seed exists and |m| is below the floor, or se is unknown).

A claim of "no difference" holds when the difference is within noise and does not hold otherwise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nerfpipe.image.metrics import METRICS, metric_of

# Differences below these are never called a difference, however small the spread (the metric registry's floors).
FLOORS = {name: m.floor for name, m in METRICS.items()}
RULE = ("A difference between two methods is the mean over seeds of the per-seed difference (paired by seed); "
        "it **holds** when it points the way the report claims and is at least twice its standard error (the "
        "sample standard deviation of the per-seed differences over the square root of their number) and at least "
        "a floor (" + ", ".join(f"{m.floor:g}{' ' + m.unit if m.unit else ''} {name}" for name, m in METRICS.items())
        + "); it **does not hold** when it is that large the other way; otherwise it is **within noise**. With one "
        "seed no standard error exists and every difference is within noise.")


def floor_for(metric: str) -> float:
    """The floor of the metric behind a result key (``psnr_moving``: PSNR's)."""
    return metric_of(metric).floor


@dataclass(frozen=True)
class Difference:
    mean: float
    se: float
    n: int
    floor: float

    @property
    def significant(self) -> bool:
        return (self.n > 1 and math.isfinite(self.se) and abs(self.mean) >= 2 * self.se
                and abs(self.mean) >= self.floor)


def difference(a: list[float] | np.ndarray, b: list[float] | np.ndarray, metric: str) -> Difference:
    """Paired difference a - b (the i-th entries share a seed); NaN pairs are dropped."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired values need the same seeds: got {a.size} and {b.size}")
    d = (a - b)[np.isfinite(a - b)]
    if d.size == 0:
        return Difference(math.nan, math.nan, 0, floor_for(metric))
    se = float(np.std(d, ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.nan
    return Difference(float(d.mean()), se, int(d.size), floor_for(metric))


def better(diff: Difference) -> str:
    """The verdict on "the first is better than the second" (higher is better)."""
    if not math.isfinite(diff.mean):
        return "not measured"
    if diff.significant:
        return "holds" if diff.mean > 0 else "does not hold"
    return "within noise"


def worse(diff: Difference) -> str:
    """The verdict on "the first is worse than the second"."""
    v = better(diff)
    return {"holds": "does not hold", "does not hold": "holds"}.get(v, v)


def no_difference(diff: Difference) -> str:
    if not math.isfinite(diff.mean):
        return "not measured"
    return "does not hold" if diff.significant else "holds"


def chain(diffs: list[Difference]) -> str:
    """"a < b < c" from the differences b - a, c - b: holds when every step holds, does not hold when any step is
    reversed beyond noise, within noise otherwise."""
    verdicts = [better(d) for d in diffs]
    if all(v == "holds" for v in verdicts):
        return "holds"
    if any(v == "does not hold" for v in verdicts):
        return "does not hold"
    return "within noise"


def fmt(diff: Difference, metric: str) -> str:
    m = metric_of(metric)
    unit, digits = f" {m.unit}" if m.unit else "", m.digits
    if not math.isfinite(diff.mean):
        return "n/a"
    se = f" ± {diff.se:.{digits}f} (se)" if math.isfinite(diff.se) else ""
    return f"{diff.mean:+.{digits}f}{unit}{se}, {diff.n} seed{'s' if diff.n != 1 else ''}"

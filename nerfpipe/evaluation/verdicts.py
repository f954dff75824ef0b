"""Verdicts on the report's claims against the spread over seeds, with one rule for all of them.

A claim "A is better than B" is judged on the per-seed differences A - B (paired by seed: both runs of a seed share
their seed, and fine-tuning runs their start checkpoint). With mean difference m over n seeds, standard error
se = (sample std of the differences) / sqrt(n) and the 95 % t-interval m ± t(0.975, n - 1) se:

- **holds** when the interval lies on the claimed side of 0;
- **does not hold** when it lies on the other side;
- **within noise** otherwise (always with one seed: no interval exists).

The size of a difference does not enter a directional verdict: the interval decides, and the number is printed
beside it. An earlier rule also asked the mean to reach a floor (0.1 dB PSNR, ...), and that made verdicts flip
between CPU kinds: the MSE sampler's PSNR loss was -0.09 dB, CI [-0.14, -0.04] in bf16 and -0.18, CI [-0.30, -0.06]
in fp32 (docs/results/cross-cpu.md), one interval off 0 on the same side as the other, one mean either side of the
floor. A threshold on the mean flips wherever an effect sits near it; the interval's side is what two draws share.

Fine-tuning runs pair by start seed and seed: the runs that continue one pretrained model share its weights, so
their seeds sample the fine-tuning but not the pretraining. Where the pairs come from several pretrained starts, a
difference is called only when every start's own mean difference has the sign of the pooled one: a gain that one
pretrained model shows and another reverses depends on the start, and is within noise.

A claim of "no difference" holds when the whole interval lies within the metric's equivalence margin (ten floors)
and comes from at least :data:`MIN_EQUIVALENCE_SEEDS` seeds, does not hold when the interval excludes 0 and the
mean exceeds a floor (a difference that small is "no significant difference" in the report's words), and is within
noise otherwise. The half-width of the interval is the smallest difference the comparison could call at its seed
count.

Why three seeds for "no difference": equivalence is shown by a narrow interval, and with two seeds (1 degree of
freedom) the interval's width is itself a lottery. The default run on three CPU set-ups (AMX and Zen 5 in bf16, AVX2
kernels in fp32; docs/results/cross-cpu.md) gave 5D against 3D intervals 0.30, 2.33 and 2.06 dB wide: "holds" on
one CPU, "within noise" on the others.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from nerfpipe.image.metrics import METRICS, metric_of

CONFIDENCE = 0.95
EQUIVALENCE_FLOORS = 10          # "no difference" holds inside +- this many floors
MIN_EQUIVALENCE_SEEDS = 3        # ... from at least this many seeds
# The metric registry's floors: the largest difference that is still "no difference" (the equivalence margin is
# EQUIVALENCE_FLOORS of them).
FLOORS = {name: m.floor for name, m in METRICS.items()}
RULE = ("A difference between two methods is the mean over seeds of the per-seed difference (paired by seed), with "
        "its 95 % t-interval (n - 1 degrees of freedom over n seeds). A claim that one is better **holds** when the "
        "interval lies on the side the report claims, **does not hold** when it lies on the other side, and is "
        "**within noise** when it contains 0; with one seed no interval exists and every difference is within "
        "noise. The size of the difference is printed beside each verdict: a verdict says which way a difference "
        "goes with 95 % confidence, not that it is large. \"No difference\" holds when the whole interval lies "
        f"within {EQUIVALENCE_FLOORS} floors of 0 ("
        + ", ".join(f"{EQUIVALENCE_FLOORS * m.floor:g}{' ' + m.unit if m.unit else ''} {m.label}"
                    for m in METRICS.values())
        + f") and comes from at least {MIN_EQUIVALENCE_SEEDS} seeds (two seeds' interval width is too unreliable to "
        "show agreement), and does not hold when the interval excludes 0 and the mean exceeds a floor. "
        "\"Detectable\" is the interval's half-width: the smallest difference the comparison could call at its "
        "seed count. Fine-tuning runs pair by pretrained start and seed; from several starts a difference is called "
        "only when each start's own mean difference has the pooled mean's sign.")


def floor_for(metric: str) -> float:
    """The floor of the metric behind a result key (``psnr_moving``: PSNR's)."""
    return metric_of(metric).floor


def t_quantile(n: int) -> float:
    """t(0.975, n - 1): the two-sided 95 % quantile of Student's t with n - 1 degrees of freedom (NaN for n < 2)."""
    return float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) if n > 1 else math.nan


@dataclass(frozen=True)
class Difference:
    mean: float
    se: float
    n: int
    floor: float
    by_start: tuple[float, ...] = ()   # each pretrained start's mean difference, where pairs come from several

    @property
    def start_consistent(self) -> bool:
        """Every start's mean difference has the pooled mean's sign (trivially where the pairs have one start)."""
        return all(m * self.mean > 0 for m in self.by_start)

    @property
    def half_width(self) -> float:
        """Of the 95 % t-interval; NaN with fewer than two seeds."""
        return t_quantile(self.n) * self.se if self.n > 1 and math.isfinite(self.se) else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return self.mean - self.half_width, self.mean + self.half_width

    @property
    def detectable(self) -> float:
        """The smallest difference this comparison could call at its seed count and spread."""
        return self.half_width

    @property
    def significant(self) -> bool:
        """The interval excludes 0 and every pretrained start agrees in sign."""
        return math.isfinite(self.half_width) and abs(self.mean) > self.half_width and self.start_consistent

    @property
    def beyond_floor(self) -> bool:
        """Significant and larger than a floor: a difference "no difference" cannot allow."""
        return self.significant and abs(self.mean) >= self.floor

    @property
    def equivalent(self) -> bool:
        """The whole interval lies within the equivalence margin, from at least MIN_EQUIVALENCE_SEEDS seeds."""
        margin = EQUIVALENCE_FLOORS * self.floor
        lo, hi = self.interval
        return (math.isfinite(self.half_width) and self.n >= MIN_EQUIVALENCE_SEEDS and -margin <= lo
                and hi <= margin)


def difference(a: list[float] | np.ndarray, b: list[float] | np.ndarray, metric: str,
               starts: list[int] | np.ndarray | None = None) -> Difference:
    """Paired difference a - b (the i-th entries share a seed, and ``starts[i]`` their pretrained start where
    given); NaN pairs are dropped."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired values need the same seeds: got {a.size} and {b.size}")
    keep = np.isfinite(a - b)
    d = (a - b)[keep]
    if d.size == 0:
        return Difference(math.nan, math.nan, 0, floor_for(metric))
    se = float(np.std(d, ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.nan
    by_start = ()
    if starts is not None:
        s = np.asarray(starts)[keep]
        by_start = tuple(float(d[s == k].mean()) for k in sorted(set(s.tolist())))
    return Difference(float(d.mean()), se, int(d.size), floor_for(metric), by_start if len(by_start) > 1 else ())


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
    """The verdict on "the two do not differ"."""
    if not math.isfinite(diff.mean):
        return "not measured"
    if diff.beyond_floor:
        return "does not hold"
    return "holds" if diff.equivalent else "within noise"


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
    """``+1.25 dB, 95 % CI [-1.93, +4.43], 2 seeds, detectable 3.18``."""
    m = metric_of(metric)
    unit, digits = f" {m.unit}" if m.unit else "", m.digits
    if not math.isfinite(diff.mean):
        return "n/a"
    seeds = f"{diff.n} seed{'s' if diff.n != 1 else ''}"
    if diff.by_start:
        seeds = (f"{diff.n} runs from {len(diff.by_start)} pretrained starts (by start "
                 + " / ".join(f"{m:+.{digits}f}" for m in diff.by_start) + ")")
    if not math.isfinite(diff.half_width):
        return f"{diff.mean:+.{digits}f}{unit}, {seeds}"
    lo, hi = diff.interval
    return (f"{diff.mean:+.{digits}f}{unit}, 95 % CI [{lo:+.{digits}f}, {hi:+.{digits}f}], {seeds}, detectable "
            f"{diff.detectable:.{digits}f}")


def fmt_short(diff: Difference, metric: str) -> str:
    """``+1.25 dB [-1.93, +4.43], 2 seeds`` (a table cell; pairs from several starts: ``6 runs, 2 starts``)."""
    m = metric_of(metric)
    unit, digits = f" {m.unit}" if m.unit else "", m.digits
    if not math.isfinite(diff.mean):
        return "n/a"
    count = (f"{diff.n} runs, {len(diff.by_start)} starts" if diff.by_start
             else f"{diff.n} seed{'s' if diff.n != 1 else ''}")
    if not math.isfinite(diff.half_width):
        return f"{diff.mean:+.{digits}f}{unit}, {count}"
    lo, hi = diff.interval
    return f"{diff.mean:+.{digits}f}{unit} [{lo:+.{digits}f}, {hi:+.{digits}f}], {count}"

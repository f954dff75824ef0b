"""The seed report's claims as data: each quote, where it stands, and the comparisons that test it (which runs of
which metrics group, on which metric, in which direction). :func:`judge` gives a comparison's verdict from the
per-run metrics; rendering them is :mod:`nerfpipe.reporting.claims`.

Runs are named as their metrics files say: ``config`` in ``ablate2d``, ``name`` (the member) in ``static`` and
``pretrain``, ``<model>-<sampler>`` in ``finetune``.

A comparison on the moving part (a ``*_moving`` metric) is judged only where its baseline (``b``) reconstructs the
moving part: its moving-pixel PSNR reaches the report's ``moving_floor_db`` on every seed; elsewhere the verdict is
"not testable here", with the numbers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import pandas as pd

from nerfpipe.evaluation import verdicts

Direction = Literal["better", "worse", "same"]
NAME_COLUMN = {"ablate2d": "config", "static": "name", "pretrain": "name", "finetune": "name"}


@dataclass(frozen=True)
class Check:
    """"``a`` is better than / worse than / the same as ``b`` on ``metric``", paired by seed, in metrics ``group``."""
    label: str
    group: str
    a: str
    b: str
    metric: str
    direction: Direction = "better"
    seed_says: str = ""            # the seed report's own figure for it, where it gives one

    @property
    def runs(self) -> tuple[str, ...]:
        return self.a, self.b


@dataclass(frozen=True)
class Chain:
    """"``names[0]`` < ``names[1]`` < ...": every step better than the one before (Table 1's orderings)."""
    label: str
    group: str
    names: tuple[str, ...]
    metric: str = "psnr"
    seed_says: str = ""

    @property
    def runs(self) -> tuple[str, ...]:
        return self.names


@dataclass(frozen=True)
class Worst:
    """"``name`` is the worst of the group": judged on the closest other run."""
    label: str
    group: str
    name: str
    metric: str = "psnr"
    seed_says: str = ""

    @property
    def runs(self) -> tuple[str, ...]:
        return (self.name,)


Comparison = Check | Chain | Worst


@dataclass(frozen=True)
class Claim:
    key: str
    section: str          # where the seed report says it
    quote: str
    checks: tuple[Comparison, ...]


def paired(runs: pd.DataFrame, group: str, a: str, b: str, metric: str) -> verdicts.Difference:
    """The per-seed difference a - b on ``metric`` over the seeds both have (fine-tuning runs: over the (start
    seed, seed) pairs both have, with each start's own mean)."""
    col = NAME_COLUMN[group]
    keys = ["start_seed", "seed"] if "start_seed" in runs else ["seed"]
    sa = runs[runs[col] == a].set_index(keys)[metric] if metric in runs else pd.Series(dtype=float)
    sb = runs[runs[col] == b].set_index(keys)[metric] if metric in runs else pd.Series(dtype=float)
    pairs = sorted(set(sa.index) & set(sb.index))
    starts = [p[0] for p in pairs] if len(keys) == 2 else None
    return verdicts.difference(sa.loc[pairs].to_numpy(), sb.loc[pairs].to_numpy(), metric, starts)


@dataclass(frozen=True)
class Judgement:
    verdict: str                   # holds / does not hold / within noise / not run / not testable here
    differences: tuple[tuple[str, verdicts.Difference], ...]     # (what, difference) behind the verdict
    note: str = ""                 # why a comparison is not testable


MOVING_BASELINE_METRIC = "psnr_moving"


def moving_part_testable(check: Comparison, runs: pd.DataFrame, floor_db: float | None) -> tuple[bool, str]:
    """Whether a comparison on the moving part may be judged: its baseline's moving-pixel PSNR reaches
    ``floor_db`` on every seed (``floor_db`` None: no such rule). Returns (testable, the numbers when not)."""
    if floor_db is None or not isinstance(check, Check) or not check.metric.endswith("_moving"):
        return True, ""
    col = NAME_COLUMN[check.group]
    base = runs.loc[runs[col] == check.b, MOVING_BASELINE_METRIC] if MOVING_BASELINE_METRIC in runs else pd.Series()
    base = base.dropna()
    if not base.empty and float(base.min()) >= floor_db:
        return True, ""
    seen = "no moving pixels scored" if base.empty else (
        f"{base.min():.2f}" + (f"-{base.max():.2f}" if base.max() > base.min() else "") + " dB")
    return False, f"`{check.b}` reconstructs no moving part here: moving-pixel PSNR {seen} < {floor_db:g} dB"


def judge(check: Comparison, runs: pd.DataFrame, moving_floor_db: float | None = None) -> Judgement:
    """The verdict of one comparison on the runs of its group (``not run`` when a run it names is absent, ``not
    testable here`` when it is about a moving part its baseline does not reconstruct)."""
    col = NAME_COLUMN[check.group]
    present = set(runs[col]) if not runs.empty and col in runs else set()
    if not set(check.runs) <= present or (not runs.empty and check.metric not in runs):
        return Judgement("not run", ())
    testable, why = moving_part_testable(check, runs, moving_floor_db)
    if not testable:
        d = paired(runs, check.group, check.a, check.b, check.metric)
        return Judgement("not testable here", ((f"{check.a} - {check.b}", d),), why)
    if isinstance(check, Chain):
        steps = tuple((f"{b} - {a}", paired(runs, check.group, b, a, check.metric))
                      for a, b in zip(check.names, check.names[1:]))
        return Judgement(verdicts.chain([d for _, d in steps]), steps)
    if isinstance(check, Worst):
        diffs = {c: paired(runs, check.group, c, check.name, check.metric) for c in present if c != check.name}
        if not diffs:
            return Judgement("not run", ())
        closest = min(diffs, key=lambda c: diffs[c].mean)
        return Judgement(verdicts.better(diffs[closest]), ((closest, diffs[closest]),))
    d = paired(runs, check.group, check.a, check.b, check.metric)
    rule = {"better": verdicts.better, "worse": verdicts.worse, "same": verdicts.no_difference}[check.direction]
    return Judgement(rule(d), ((f"{check.a} - {check.b}", d),))


T1 = "ablate2d"
CLAIMS: dict[str, Claim] = {c.key: c for c in (
    Claim("2d_capacity", "Sec. 2", "With more layers, more dimensions, larger frequency and with positional "
                                   "embedding, we obtain better results.",
          (Chain("more layers (3 < 4 < 5 at width 1024)", T1, ("l3", "l4", "l5"),
                 seed_says="+1.15, +0.38 dB (Table 1)"),
           Chain("more width (64 < 256 < 1024 at 4 layers)", T1, ("w64", "w256", "l4"),
                 seed_says="+3.03, +2.93 dB (Table 1)"),
           Chain("more PE frequencies (2 < 5 < 10)", T1, ("f2", "f5", "l4"),
                 seed_says="+2.93, +3.18 dB (Table 1)"),
           Worst("no PE is the worst row", T1, "nope",
                 seed_says="-7.35 dB against l4; -1.24 against f2, the closest (Table 1)"))),
    Claim("2d_no_pe", "Sec. 2", "The removal of positional embedding has the most significant effect, with a drop "
                                "of 7.35 in PSNR.", ()),
    Claim("static_pe", "Sec. 3.2", "if the 3D coordinates are directly used ... without using high-frequency "
                                   "positional encoding, the rendered view will be too smooth and lose many detailed "
                                   "geometric structures and textures",
          (Check("5D with PE beats 5D without PE", "static", "nerf5d", "nerf5d_nope", "psnr"),
           Check("... and keeps more detail (detail ratio, 1 = the truth's)", "static", "nerf5d", "nerf5d_nope",
                 "detail"))),
    Claim("static_dirs", "Sec. 3.2", "using or not using the viewing direction as an additional input makes no "
                                     "significant difference when there is no specular reflection.",
          (Check("no difference between 5D and 3D", "static", "nerf5d", "nerf3d", "psnr", "same"),)),
    Claim("dynamic", "Sec. 4.2", "Time-NeRF performs better than D-NeRF in PSNR and SSIM.",
          (Check("T-NeRF beats D-NeRF in PSNR", "pretrain", "tnerf", "dnerf", "psnr"),
           Check("... and in SSIM", "pretrain", "tnerf", "dnerf", "ssim"),
           Check("on the moving pixels (PSNR)", "pretrain", "tnerf", "dnerf", "psnr_moving"),
           Check("on the static pixels (PSNR)", "pretrain", "tnerf", "dnerf", "psnr_static"))),
    Claim("mse_psnr", "Sec. 5", "Our method performs worse than anchor method in terms of PSNR.",
          (Check("the MSE sampler's PSNR is lower than uniform's", "finetune", "dnerf-mse", "dnerf-uniform", "psnr",
                 "worse"),)),
    Claim("mse_detail", "Sec. 5", "Our method shows better perspective quality, especially for details.",
          (Check("the MSE sampler gives more detail on whole frames (detail ratio)", "finetune", "dnerf-mse",
                 "dnerf-uniform", "detail"),
           Check("the MSE sampler gives higher MS-SSIM", "finetune", "dnerf-mse", "dnerf-uniform", "msssim"),
           Check("the MSE sampler gives higher VIF", "finetune", "dnerf-mse", "dnerf-uniform", "vif"))),
    Claim("delta_psnr", "Sec. 6.3", "our method shows 0.2 improvement in PSNR and steady increasement in SSIM",
          (Check("the delta sampler gives higher PSNR (the report: +0.2 dB)", "finetune", "tnerf-delta",
                 "tnerf-uniform", "psnr", seed_says="+0.2 dB (Fig. 17)"),
           Check("the delta sampler gives higher SSIM", "finetune", "tnerf-delta", "tnerf-uniform", "ssim"))),
    Claim("delta_sharper", "Sec. 6.3", "we could see our method obtain better details in shovel part which is also "
                                       "the moving part",
          (Check("the delta sampler gives higher PSNR on the moving pixels", "finetune", "tnerf-delta",
                 "tnerf-uniform", "psnr_moving"),
           Check("the delta sampler gives more detail on the moving pixels (detail ratio)", "finetune", "tnerf-delta",
                 "tnerf-uniform", "detail_moving"),
           Check("the delta sampler gives higher MS-SSIM around the moving part", "finetune", "tnerf-delta",
                 "tnerf-uniform", "msssim_moving"))),
)}

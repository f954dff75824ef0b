"""Tables of results: the mean and spread of each score over the seeds of a method, and the fine-tuning comparison:
one row per (run, evaluation step), summarised per (model, sampler, step) with the mean and sample std over its runs
(every start seed and seed) and, for a guided sampler, the paired difference to uniform (the same model, start seed,
seed and step)."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd


def seed_table(results: dict[tuple[str, int], dict], spread_keys: tuple[str, ...],
               mean_keys: tuple[str, ...] = (), first_keys: tuple[str, ...] = ()) -> pd.DataFrame:
    """One row per method from ``{(name, seed): metrics}``: ``k`` (mean) and ``k_std`` (sample std over seeds,
    NaN with one seed) for ``spread_keys``, the mean for ``mean_keys``, the first seed's value for ``first_keys``."""
    names = list(dict.fromkeys(name for name, _ in results))
    rows = []
    for name in names:
        runs = [r for (n, _), r in results.items() if n == name]
        row = {"name": name, "seeds": len(runs)}
        for k in first_keys:
            row[k] = runs[0].get(k)
        for k in spread_keys:
            vals = np.array([r.get(k, math.nan) for r in runs], dtype=float)
            row[k] = float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
            row[f"{k}_std"] = float(np.std(vals[np.isfinite(vals)], ddof=1)) if np.isfinite(vals).sum() > 1 else math.nan
        for k in mean_keys:
            vals = np.array([r.get(k, math.nan) for r in runs], dtype=float)
            row[k] = float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


SCORES = ("psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static")
COSTS = ("train_seconds", "sampler_seconds")


PAIR_KEYS = ["start_seed", "seed"]     # a guided run and its uniform twin share both


def run_rows(metrics: dict[tuple[str, str, int, int], dict]) -> pd.DataFrame:
    """``{(model, sampler, start_seed, seed): metrics file}`` -> one row per evaluation step of every run."""
    rows = []
    for (model, sampler, start, seed), m in metrics.items():
        for step, r in m["steps"].items():
            rows.append({"model": model, "sampler": sampler, "start_seed": start, "seed": seed, "step": int(step),
                         "fallback": m.get("sampler_fallback"), "map_seconds": m.get("map_seconds", math.nan),
                         **{k: v for k, v in r.items() if isinstance(v, (int, float))}})
    return pd.DataFrame(rows)


def _std(x: pd.Series) -> float:
    x = x.dropna()
    return float(x.std(ddof=1)) if len(x) > 1 else math.nan


def finetune_table(rows: pd.DataFrame) -> pd.DataFrame:
    scores = [k for k in rows.columns if k not in ("model", "sampler", *PAIR_KEYS, "step", "fallback",
                                                   "map_seconds", *COSTS)]
    ordered = [k for k in SCORES if k in scores] + [k for k in scores if k not in SCORES]
    out = []
    for (model, sampler, step), grp in rows.groupby(["model", "sampler", "step"], sort=False):
        row = {"model": model, "sampler": sampler, "step": step, "starts": grp["start_seed"].nunique(),
               "seeds": len(grp)}
        for k in ordered:
            row[k], row[f"{k}_std"] = float(grp[k].mean()), _std(grp[k])
        for k in COSTS:
            row[k] = float(grp[k].mean())
        row["map_seconds"] = float(grp["map_seconds"].mean())
        row["fallbacks"] = int(grp["fallback"].notna().sum())
        base = rows[(rows["model"] == model) & (rows["sampler"] == "uniform") & (rows["step"] == step)]
        if sampler != "uniform" and not base.empty:
            paired = grp.merge(base, on=PAIR_KEYS, suffixes=("", "_uniform"))
            for k in ("psnr", "ssim", "psnr_moving", *[k for k in ordered if k not in SCORES]):
                if k in paired and f"{k}_uniform" in paired:
                    diff = paired[k] - paired[f"{k}_uniform"]
                    row[f"{k}_vs_uniform"], row[f"{k}_vs_uniform_std"] = float(diff.mean()), _std(diff)
        out.append(row)
    table = pd.DataFrame(out)
    return table.replace({np.nan: math.nan})

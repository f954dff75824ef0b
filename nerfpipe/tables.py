"""Tables of results: the mean and spread of each score over the seeds of a method."""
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

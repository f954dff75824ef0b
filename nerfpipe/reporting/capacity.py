"""The right-sizing chart: each scene's candidates, validation PSNR against training seconds and against parameters."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from nerfpipe.reporting.style import plt, save


def plot_capacity(table: pd.DataFrame, tolerance_db: float, out: str | Path) -> None:
    """One row per scene group; the chosen candidate ringed and the band within ``tolerance_db`` of the best
    shaded."""
    groups = list(dict.fromkeys(table["group"]))
    fig, axes = plt.subplots(len(groups), 2, figsize=(10, 3.8 * len(groups)), squeeze=False)
    for row, group in zip(axes, groups):
        grp = table[table["group"] == group]
        best = grp["psnr"].max()
        for ax, x, label in ((row[0], "train_seconds", "training seconds"), (row[1], "params", "parameters")):
            ax.axhspan(best - tolerance_db, best, color="C2", alpha=0.12, lw=0,
                       label=f"within {tolerance_db:g} dB of the best")
            ax.scatter(grp[x], grp["psnr"], color="C0", s=25)
            chosen = grp[grp["chosen"]]
            ax.scatter(chosen[x], chosen["psnr"], s=160, facecolors="none", edgecolors="C3", lw=1.5, label="chosen")
            for _, r in grp.iterrows():
                ax.annotate(r["candidate"], (r[x], r["psnr"]), fontsize=7, xytext=(4, 3), textcoords="offset points")
            ax.set_xscale("log")
            ax.set_xlabel(f"{label} (log scale)")
            ax.set_ylabel("validation PSNR (dB)")
            ax.set_title(f"{group} scene: PSNR against {label}", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"Right-sizing: every candidate trained {int(table['steps'].iloc[0])} steps", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    save(fig, out)

"""Figures of the fine-tuning comparison (report Figs. 9, 11, 12, 15-17): scores against steps per model and pixel
sampler with the spread over seeds, and the same test frame (and a crop around its moving part) for every sampler
at every evaluation step."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from nerfpipe.reporting.style import plt, save

SAMPLER_COLORS = {"uniform": "C0", "mse": "C3", "delta": "C2"}


def plot_curves(runs: pd.DataFrame, out: str | Path, keys: tuple[str, ...] = ("psnr", "ssim", "psnr_moving"),
                start: pd.DataFrame | None = None) -> None:
    """One column per model, one row per score on a y-scale shared along the row; the line is the mean over runs
    (start seeds x seeds), the band their range, and every line starts at the pretrained models' mean score
    (``start``: one row per model and start seed, at its pretraining step)."""
    keys = tuple(k for k in keys if k in runs and runs[k].notna().any())
    models = list(dict.fromkeys(runs["model"]))
    fig, axes = plt.subplots(len(keys), len(models), figsize=(4.6 * len(models), 3.2 * len(keys)), squeeze=False,
                             sharey="row")
    for j, model in enumerate(models):
        first = None if start is None or start.empty else start[start["model"] == model]
        for i, key in enumerate(keys):
            ax = axes[i, j]
            origin = None
            if first is not None and not first.empty and key in first:
                origin = (int(first["step"].iloc[0]), float(first[key].mean()))
                ax.plot(*origin, "k*", ms=9, label="pretrained start", zorder=3)
            for sampler, grp in runs[runs["model"] == model].groupby("sampler", sort=False):
                stats = grp.groupby("step")[key].agg(["mean", "min", "max", "count"])
                color = SAMPLER_COLORS.get(sampler)
                xs, ys = list(stats.index), list(stats["mean"])
                if origin is not None:
                    xs, ys = [origin[0], *xs], [origin[1], *ys]
                ax.plot(xs, ys, "o-", color=color, ms=4, label=f"{sampler} ({int(stats['count'].max())} runs)")
                ax.fill_between(stats.index, stats["min"], stats["max"], color=color, alpha=0.2, lw=0)
            ax.set_xlabel("step")
            ax.xaxis.set_major_locator(MaxNLocator(nbins=4, integer=True, prune="lower"))
            ax.set_ylabel(key.replace("_", " ") + (" (dB)" if key.startswith("psnr") else ""))
            ax.set_title(f"{model}: {key.replace('_', ' ')}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Fine-tuning from the pretrained models: mean and range over runs (report Figs. 9 and 17)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    save(fig, out)


def plot_frames(renders: dict[str, dict[int, np.ndarray]], gt: np.ndarray, out: str | Path, title: str,
                box: tuple[int, int, int, int] | None = None, scores: dict | None = None) -> None:
    """Rows: pixel samplers; columns: evaluation steps and the ground truth. ``box`` crops every panel."""
    samplers = list(renders)
    steps = sorted({s for r in renders.values() for s in r})
    crop = (lambda im: im) if box is None else (lambda im: im[box[0]:box[2], box[1]:box[3]])
    fig, axes = plt.subplots(len(samplers), len(steps) + 1, figsize=(2.4 * (len(steps) + 1), 2.5 * len(samplers)),
                             squeeze=False)
    for i, sampler in enumerate(samplers):
        for j, step in enumerate(steps):
            ax = axes[i, j]
            if step in renders[sampler]:
                ax.imshow(crop(renders[sampler][step]), interpolation="nearest")   # a crop's pixels, not smoothed
            label = f"{sampler}, step {step}"
            if scores and (sampler, step) in scores:
                label += f"\n{scores[(sampler, step)]:.2f} dB"
            ax.set_title(label, fontsize=8)
        axes[i, -1].imshow(crop(gt), interpolation="nearest")
        axes[i, -1].set_title("ground truth", fontsize=8)
    for ax in axes.flat:
        if ax.get_images():          # a thin frame: a crop's white background would otherwise melt into the page
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_edgecolor("0.6")
                spine.set_linewidth(0.6)
        else:
            ax.axis("off")
    if box is not None:
        title += (f"\n{box[2] - box[0]} x {box[3] - box[1]} px crops, enlarged with nearest-neighbour "
                  "interpolation (each pixel a flat square, nothing smoothed)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93 if box is None else 0.9))
    save(fig, out)

"""Figures of the fine-tuning comparison (report Figs. 9, 11, 12, 15-17): scores against steps per model and pixel
sampler with the spread over seeds, and the same test frame (and a crop around its moving part) for every sampler
at every evaluation step."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from nerfpipe.reporting.style import plt, save

SAMPLER_COLORS = {"uniform": "C0", "mse": "C3", "delta": "C2"}


def plot_curves(runs: pd.DataFrame, out: str | Path, keys: tuple[str, ...] = ("psnr", "ssim", "psnr_moving")) -> None:
    """One column per model, one row per score; the line is the mean over runs (start seeds x seeds), the band their range."""
    keys = tuple(k for k in keys if k in runs and runs[k].notna().any())
    models = list(dict.fromkeys(runs["model"]))
    fig, axes = plt.subplots(len(keys), len(models), figsize=(4.6 * len(models), 3.2 * len(keys)), squeeze=False)
    for j, model in enumerate(models):
        for i, key in enumerate(keys):
            ax = axes[i, j]
            for sampler, grp in runs[runs["model"] == model].groupby("sampler", sort=False):
                stats = grp.groupby("step")[key].agg(["mean", "min", "max", "count"])
                color = SAMPLER_COLORS.get(sampler)
                ax.plot(stats.index, stats["mean"], "o-", color=color, ms=4,
                        label=f"{sampler} ({int(stats['count'].max())} runs)")
                ax.fill_between(stats.index, stats["min"], stats["max"], color=color, alpha=0.2, lw=0)
            ax.set_xlabel("step")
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
                ax.imshow(crop(renders[sampler][step]))
            label = f"{sampler}, step {step}"
            if scores and (sampler, step) in scores:
                label += f"\n{scores[(sampler, step)]:.2f} dB"
            ax.set_title(label, fontsize=8)
        axes[i, -1].imshow(crop(gt))
        axes[i, -1].set_title("ground truth", fontsize=8)
    for ax in axes.flat:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save(fig, out)

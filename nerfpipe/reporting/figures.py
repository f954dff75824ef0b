"""Figures of the evaluation stages: training curves with the spread over seeds, ground truth beside each model's
render, speed against accuracy, and GIFs. Matplotlib (Agg) only; no model code."""
from __future__ import annotations

import math
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pandas as pd
from matplotlib.ticker import LogLocator, MaxNLocator

from nerfpipe.image.io import to_uint8
from nerfpipe.reporting.labels import place_labels
from nerfpipe.reporting.style import plt, save
from nerfpipe.training.logs import has_series, read_series


def _mean_band(frames: list[pd.DataFrame], x: str, y: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and min/max of ``y`` over runs at the ``x`` values all runs share."""
    common = sorted(set.intersection(*(set(f[x]) for f in frames)))
    vals = np.array([[float(f.set_index(x).loc[s, y]) for s in common] for f in frames])
    return np.array(common), vals.mean(axis=0), np.stack([vals.min(axis=0), vals.max(axis=0)])


def plot_curves(log_dirs: dict[str, list[Path]], out: str | Path, title: str) -> None:
    """Loss and PSNR over steps per method; the line is the mean over its seeds, the band their range."""
    fig, (ax_loss, ax_psnr) = plt.subplots(1, 2, figsize=(11, 4))
    for i, (name, dirs) in enumerate(log_dirs.items()):
        color = f"C{i}"
        train = [read_series(d, "train") for d in dirs]
        steps, loss, band = _mean_band(train, "step", "loss")
        ax_loss.plot(steps, loss, color=color, lw=1, label=f"{name} ({len(dirs)} seeds)")
        ax_loss.fill_between(steps, band[0], band[1], color=color, alpha=0.2, lw=0)
        steps, psnr, _ = _mean_band(train, "step", "psnr")
        ax_psnr.plot(steps, psnr, color=color, lw=1, alpha=0.5, label=f"{name} (train rays)")
        if all(has_series(d, "val") for d in dirs):
            steps, vpsnr, band = _mean_band([read_series(d, "val") for d in dirs], "step", "psnr")
            ax_psnr.errorbar(steps, vpsnr, yerr=[vpsnr - band[0], band[1] - vpsnr], fmt="o-", color=color, ms=4,
                             capsize=2, label=f"{name} (held-out views)")
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("step")
    ax_loss.set_ylabel("training loss (MSE, coarse + fine)")
    ax_psnr.set_xlabel("step")
    ax_psnr.set_ylabel("PSNR (dB)")
    for ax in (ax_loss, ax_psnr):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    save(fig, out)


def plot_views(gt: np.ndarray, renders: dict[str, np.ndarray], scores: dict[str, float], out: str | Path,
               title: str, mask: np.ndarray | None = None) -> None:
    """Ground truth beside each model's render of the same test view (optionally with the motion mask)."""
    panels = [("ground truth", gt)] + [(f"{n}\n{scores[n]:.2f} dB", img) for n, img in renders.items()]
    if mask is not None:
        panels.append(("moving pixels (mask)", mask.astype(np.float32)))
    fig, axes = plt.subplots(1, len(panels), figsize=(2.8 * len(panels), 3.2), squeeze=False)
    for ax, (name, img) in zip(axes[0], panels):
        ax.imshow(np.clip(img, 0, 1), cmap="gray" if img.ndim == 2 else None, vmin=0, vmax=1)
        ax.set_title(name, fontsize=8)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.92))      # leave the suptitle its own row above the panel titles
    save(fig, out)


def plot_speed_accuracy(table: pd.DataFrame, out: str | Path, title: str, x: str = "train_seconds",
                        scored_on: str = "test") -> None:
    """Mean training seconds (log axis) against mean PSNR per method, with the spread over seeds as error bars and
    labels placed where they overlap nothing (``scored_on``: what the PSNR is measured on)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    biggest = max(float(table["params"].max()), 1.0)
    records = table.to_dict("records")
    for i, r in enumerate(records):
        err = r.get("psnr_std")
        ax.errorbar(r[x], r["psnr"], yerr=None if err is None or math.isnan(err) else err, fmt="o", color=f"C{i}",
                    ms=4 + 8 * math.sqrt(r["params"] / biggest), capsize=3)
    spread = float(table[x].max()) / max(float(table[x].min()), 1e-9)
    if spread > 10:          # a log axis only where the times span a decade; within one it labels minor ticks
        ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator() if spread > 10 else MaxNLocator(nbins=5, prune="lower"))
    ax.set_xlabel(x.replace("_", " ") + " (mean over seeds" + (", log scale)" if spread > 10 else ")"))
    ax.set_ylabel(f"PSNR on the {scored_on} (dB, mean ± std over seeds)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.margins(x=0.3, y=0.2)
    if spread <= 10:
        ax.set_xlim(max(ax.get_xlim()[0], 0.0), ax.get_xlim()[1])     # no negative seconds
    fig.tight_layout()
    ax.set_xlim(ax.get_xlim())
    ax.set_ylim(ax.get_ylim())
    place_labels(ax, [(r[x], r["psnr"]) for r in records],
                 [f"{r['name']} ({r['params'] / 1e3:.0f}k params)" for r in records], fontsize=7.5)
    save(fig, out)


def plot_failures(worst: dict[str, tuple[float, str, np.ndarray, np.ndarray]], out: str | Path, title: str) -> None:
    """Failure gallery: per method its worst test view (``{name: (psnr, label, render, ground truth)}``) beside the
    ground truth, with the PSNR."""
    fig, axes = plt.subplots(2, len(worst), figsize=(2.6 * len(worst), 5.4), squeeze=False)
    for j, (name, (psnr, label, render, gt)) in enumerate(worst.items()):
        axes[0, j].imshow(np.clip(render, 0, 1))
        axes[0, j].set_title(f"{name}\n{label}: {psnr:.2f} dB", fontsize=8)
        axes[1, j].imshow(np.clip(gt, 0, 1))
        axes[1, j].set_title("ground truth", fontsize=8)
    for ax in axes.flat:
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save(fig, out)


def save_gif(images: list[np.ndarray], out: str | Path, fps: int = 12) -> None:
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(out, [to_uint8(im) for im in images], duration=1.0 / fps, loop=0)

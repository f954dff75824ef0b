"""Figures of the weight maps (report Figs. 10, 13 and 14): the MSE-patch map of a training frame and pixels drawn
from it, and the D-NeRF delta map with its moving-region mask over frames."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from nerfpipe.reporting.style import plt, save


def _busiest(values: np.ndarray, k: int) -> list[int]:
    """``k`` frames spread over the sequence, each the one with the most mass in its slice (they show the maps)."""
    n = values.shape[0]
    edges = np.linspace(0, n, k + 1).astype(int)
    return [int(lo + np.argmax(values[lo:hi].reshape(hi - lo, -1).sum(axis=1))) for lo, hi in zip(edges, edges[1:])
            if hi > lo]


def plot_mse_map(weights: np.ndarray, images: np.ndarray, out: str | Path, *, seed: int, patch: int,
                 exponent: float, samples: int = 3000) -> None:
    """Fig. 10: a training frame, its weight map (block MSE ** exponent) and ``samples`` pixels drawn from the
    frame's weights as dots (magenta rather than the report's black, which vanish on a checkered floor)."""
    frame = _busiest(weights, 1)[0]
    w = weights[frame]
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6))
    axes[0].imshow(np.clip(images[frame], 0, 1))
    axes[0].set_title(f"training frame {frame}", fontsize=9)
    im = axes[1].imshow(w / w.max() if w.max() > 0 else w, cmap="magma", vmin=0, vmax=1)
    axes[1].set_title(f"weight (block MSE ^ {exponent:g}, {patch}x{patch} blocks)", fontsize=9)
    fig.colorbar(im, ax=axes[1], fraction=0.046, pad=0.04, label="weight / max")
    axes[2].imshow(np.clip(images[frame], 0, 1))
    if w.sum() > 0:
        rng = np.random.default_rng(0)
        pick = rng.choice(w.size, size=samples, p=(w / w.sum()).reshape(-1))
        rows, cols = np.divmod(pick, w.shape[1])
        axes[2].scatter(cols, rows, s=3, c="magenta", marker=".", linewidths=0)
    axes[2].set_title(f"{samples} pixels drawn from the map", fontsize=9)
    for ax in axes:
        ax.axis("off")
    fig.suptitle(f"MSE-patch sampler (report Sec. 5, Fig. 10), pretrained seed {seed}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    save(fig, out)


def plot_delta_map(delta: np.ndarray, mask: np.ndarray, images: np.ndarray, truth: np.ndarray | None,
                   out: str | Path, *, seed: int, scores: dict, frames: int = 2, variant: str = "report",
                   map_label: str = "sum |dx|_1") -> None:
    """Figs. 13-14: for a few frames, the map the mask ``variant`` thresholds (the report's: the sum of |dx|_1
    along each ray; ``map_label`` names it) and the mask in green over the frame (with the ground-truth moving
    pixels outlined in red, where the scene has them)."""
    picks = _busiest(delta, frames)
    fig, axes = plt.subplots(len(picks), 3, figsize=(10, 3.3 * len(picks)), squeeze=False)
    vmax = float(np.quantile(delta, 0.999)) or 1.0
    for row, f in zip(axes, picks):
        row[0].imshow(np.clip(images[f], 0, 1))
        row[0].set_title(f"training frame {f}", fontsize=9)
        im = row[1].imshow(delta[f], cmap="viridis", vmin=0, vmax=vmax)
        fig.colorbar(im, ax=row[1], fraction=0.046, pad=0.04, label=map_label)
        row[1].set_title(f"map of the `{variant}` mask", fontsize=9)
        overlay = images[f].copy()
        overlay[mask[f]] = 0.35 * overlay[mask[f]] + 0.65 * np.array([0.1, 0.85, 0.2])
        row[2].imshow(np.clip(overlay, 0, 1))
        if truth is not None and truth[f].any():
            row[2].contour(truth[f].astype(float), levels=[0.5], colors="red", linewidths=0.8)
        row[2].set_title("mask (green)" + (", ground truth (red)" if truth is not None else ""), fontsize=9)
        for ax in row:
            ax.axis("off")
    iou = scores.get("iou", math.nan)
    note = f"IoU {iou:.2f}, precision {scores['precision']:.2f}, recall {scores['recall']:.2f}" if not math.isnan(
        iou) else "no ground-truth masks"
    fig.suptitle(f"Moving-region mask `{variant}` (report Sec. 6, Figs. 13-14), seed {seed}: {note}", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    save(fig, out)

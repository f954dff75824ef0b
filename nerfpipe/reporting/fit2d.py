"""Figures of the 2D fit (report Sec. 2, Fig. 1): every Table 1 row's reconstruction beside the image, and training
seconds against PSNR."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from nerfpipe.fit2d.table import run_dir
from nerfpipe.image.io import read_rgb_png
from nerfpipe.reporting import figures
from nerfpipe.reporting.style import save


def _label(row) -> str:
    pe = f"PE {row['freqs']}" if row["pe"] else "no PE"
    return f"{row['name']}: {row['layers']}x{row['width']}, {pe}"


def plot_reconstructions(table: pd.DataFrame, image_path: str | Path, runs_dir: str | Path, seed: int,
                         out: str | Path) -> None:
    import matplotlib.pyplot as plt
    gt = read_rgb_png(image_path)
    n = len(table) + 1
    cols = min(n, 5)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.8 * cols, 3.3 * rows), squeeze=False, layout="constrained")
    panels = [("ground truth", gt)] + [
        (f"{_label(r)}\n{r['psnr']:.2f} dB mean ({r['psnr_report']:.1f} report)",
         read_rgb_png(run_dir(runs_dir, r["name"], seed) / "recon.png"))
        for r in table.to_dict("records")]
    for ax in axes.flat:
        ax.axis("off")
    for ax, (title, img) in zip(axes.flat, panels):
        ax.imshow(img)
        ax.set_title(title, fontsize=7)
    fig.suptitle(f"2D fit: reconstructions of seed {seed}", fontsize=9)   # constrained layout: titles get room
    save(fig, out)


def plot_speed_accuracy(table: pd.DataFrame, out: str | Path) -> None:
    figures.plot_speed_accuracy(table.assign(name=[_label(r) for r in table.to_dict("records")]), out,
                                "2D fit: train seconds vs PSNR (marker size ~ parameters)", scored_on="fitted image")

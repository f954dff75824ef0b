"""Collect the 2D-ablation runs into Table 1 (mean and spread over seeds), one metrics file per run, and figures."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import figures
from .config.fit2d import Fit2DModelConfig
from .tables import seed_table
from .images import read_rgb_png
from .utils import read_json, write_json

RESULT_KEYS = ("psnr", "psnr_report", "ssim", "train_seconds", "params", "steps")
TABLE_COLUMNS = ["name", "layers", "width", "freqs", "pe", "seeds", "params", "psnr", "psnr_std", "psnr_report",
                 "ssim", "ssim_std", "train_seconds"]


def run_dir(runs_dir: str | Path, name: str, seed: int) -> Path:
    return Path(runs_dir) / f"{name}-{seed}"


def collect(configs: dict[str, Fit2DModelConfig], seeds: tuple[int, ...], runs_dir: str | Path,
            metrics_dir: str | Path) -> pd.DataFrame:
    """Table 1: one row per named config, mean and std over ``seeds`` of ``runs_dir/<name>-<seed>/result.json``;
    writes ``metrics_dir/<name>-<seed>.json`` (one file per run, shared keys, so ``dvc metrics show`` is a table)."""
    results = {}
    for name in configs:
        for seed in seeds:
            result = read_json(run_dir(runs_dir, name, seed) / "result.json")
            results[(name, seed)] = {k: result[k] for k in RESULT_KEYS}
            write_json({"config": name, "seed": seed, **results[(name, seed)], "precision": result.get("precision", ""),
                        "peak_rss_mb": result.get("peak_rss_mb", float("nan"))}, Path(metrics_dir) / f"{name}-{seed}.json")
    table = seed_table(results, ("psnr", "ssim"), ("psnr_report", "train_seconds"), ("params",))
    cfg_cols = pd.DataFrame([{"layers": c.layers, "width": c.width, "freqs": c.freqs, "pe": c.pe}
                             for c in configs.values()])
    return pd.concat([table[["name"]], cfg_cols, table.drop(columns="name")], axis=1)[TABLE_COLUMNS]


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
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.9 * rows), squeeze=False)
    panels = [("ground truth", gt)] + [
        (f"{_label(r)}\n{r['psnr']:.2f} dB mean ({r['psnr_report']:.1f} report)",
         read_rgb_png(run_dir(runs_dir, r["name"], seed) / "recon.png"))
        for r in table.to_dict("records")]
    for ax in axes.flat:
        ax.axis("off")
    for ax, (title, img) in zip(axes.flat, panels):
        ax.imshow(img)
        ax.set_title(title, fontsize=7)
    fig.suptitle(f"2D fit: reconstructions of seed {seed}", fontsize=9)
    fig.tight_layout()
    figures.save(fig, out)


def plot_speed_accuracy(table: pd.DataFrame, out: str | Path) -> None:
    figures.plot_speed_accuracy(table.assign(name=[_label(r) for r in table.to_dict("records")]), out,
                                "2D fit: train seconds vs PSNR (marker size ~ parameters)")

"""Collect the 2D-ablation runs into Table 1 (CSV + DVC metrics) and its figures."""
from __future__ import annotations

from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .config import Fit2DModelConfig
from .image2d import read_image
from .utils import read_json, write_json

TABLE_COLUMNS = ["name", "layers", "width", "freqs", "pe", "params", "psnr", "psnr_report", "ssim", "train_seconds"]


def collect(configs: dict[str, Fit2DModelConfig], runs_dir: str | Path) -> pd.DataFrame:
    """One row per named config, read from ``runs_dir/<name>/result.json``; the config columns come from params."""
    rows = []
    for name, cfg in configs.items():
        result = read_json(Path(runs_dir) / name / "result.json")
        rows.append({"name": name, "layers": cfg.layers, "width": cfg.width, "freqs": cfg.freqs, "pe": cfg.pe,
                     **{k: result[k] for k in ("params", "psnr", "psnr_report", "ssim", "train_seconds")}})
    return pd.DataFrame(rows, columns=TABLE_COLUMNS)


def write_table(table: pd.DataFrame, csv_path: str | Path, metrics_path: str | Path) -> None:
    Path(csv_path).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(csv_path, index=False, float_format="%.4f")
    metrics = {row["name"]: {"psnr": round(row["psnr"], 4), "psnr_report": round(row["psnr_report"], 4),
                             "ssim": round(row["ssim"], 5), "params": int(row["params"]),
                             "train_seconds": round(row["train_seconds"], 2)}
               for row in table.to_dict("records")}
    write_json(metrics, metrics_path)


def _label(row) -> str:
    pe = f"PE {row['freqs']}" if row["pe"] else "no PE"
    return f"{row['name']}: {row['layers']}x{row['width']}, {pe}"


def plot_reconstructions(table: pd.DataFrame, image_path: str | Path, runs_dir: str | Path, out: str | Path) -> None:
    gt = read_image(image_path)
    n = len(table) + 1
    cols = min(n, 5)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.9 * rows), squeeze=False)
    panels = [("ground truth", gt)] + [
        (f"{_label(r)}\n{r['psnr']:.2f} dB ({r['psnr_report']:.1f} report)", read_image(Path(runs_dir) / r["name"] / "recon.png"))
        for r in table.to_dict("records")]
    for ax in axes.flat:
        ax.axis("off")
    for ax, (title, img) in zip(axes.flat, panels):
        ax.imshow(img)
        ax.set_title(title, fontsize=7)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_speed_accuracy(table: pd.DataFrame, out: str | Path, title: str = "2D fit: speed vs accuracy") -> None:
    fig, ax = plt.subplots(figsize=(6, 4.2))
    colors = ["tab:red" if not pe else "tab:blue" for pe in table["pe"]]
    ax.scatter(table["train_seconds"], table["psnr"], c=colors, s=20 + 60 * np.sqrt(table["params"] / table["params"].max()))
    for r in table.to_dict("records"):
        ax.annotate(_label(r), (r["train_seconds"], r["psnr"]), fontsize=7, xytext=(4, 3), textcoords="offset points")
    ax.set_xlabel("train seconds")
    ax.set_ylabel("PSNR (dB, peak 1)")
    ax.set_title(f"{title}  (marker area ~ parameters; red: no PE)", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)

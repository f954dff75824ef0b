"""Collect the 2D-ablation runs into Table 1 (mean and spread over seeds) and one metrics file per run."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from nerfpipe.config.fit2d import Fit2DModelConfig
from nerfpipe.core.files import read_json, write_json
from nerfpipe.evaluation.tables import seed_table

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

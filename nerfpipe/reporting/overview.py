"""Views across the whole pipeline for the report: every trained run's training seconds against its test PSNR
with the Pareto front of each experiment, the seconds each method took to reach given validation PSNRs, and our
Table 1 against the reproduced report's."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from nerfpipe.core.files import read_json
from nerfpipe.reporting.labels import place_labels
from nerfpipe.reporting.style import plt, save
from nerfpipe.training.logs import has_series, read_series

GROUP_MARKERS = {"2D fit (Table 1)": "s", "static NeRF": "o", "dynamic pretrain": "^", "dynamic fine-tune": "D"}


def finetune_runs(metrics_dir: Path) -> list[Path]:
    """The metrics files of the configured fine-tuning runs: ``metrics/finetune``, an output of ``eval_finetune``
    alone (DVC empties it before the stage runs, so a run removed from params.yaml leaves nothing there)."""
    return sorted((metrics_dir / "finetune").glob("*.json"))


def collect_runs(metrics_dir: Path) -> pd.DataFrame:
    """One row per trained run: experiment, method, seed, training seconds (fine-tuning: pretraining included) and
    test PSNR, from the per-run metrics files."""
    rows = []
    for group, folder, key in (("2D fit (Table 1)", "ablate2d", "config"), ("static NeRF", "static", "name"),
                               ("dynamic pretrain", "pretrain", "name")):
        for path in sorted((metrics_dir / folder).glob("*.json")):
            m = read_json(path)
            rows.append({"group": group, "method": m[key], "seed": m["seed"], "train_seconds": m["train_seconds"],
                         "psnr": m["psnr"], "run": path.stem})
    pretrain = {(r["method"], r["seed"]): r["train_seconds"] for r in rows if r["group"] == "dynamic pretrain"}
    for path in finetune_runs(metrics_dir):
        m = read_json(path)
        before = pretrain.get((m["model"], m.get("start_seed", 0)), math.nan)     # the pretraining it continues
        rows.append({"group": "dynamic fine-tune", "method": f"{m['model']}-{m['sampler']}", "seed": m["seed"],
                     "train_seconds": before + m["train_seconds"], "psnr": m["psnr"], "run": path.stem})
    return pd.DataFrame(rows)


def pareto_front(points: pd.DataFrame) -> pd.DataFrame:
    """The methods no other method beats on both time (lower) and PSNR (higher), sorted by time."""
    pts = points.sort_values(["train_seconds", "psnr"], ascending=[True, False])
    front, best = [], -math.inf
    for _, r in pts.iterrows():
        if r["psnr"] > best:
            front.append(r)
            best = r["psnr"]
    return pd.DataFrame(front)


def plot_speed_accuracy(runs: pd.DataFrame, out: str | Path, *, dpi: int, width: float) -> pd.DataFrame:
    """Mean training seconds (log axis) against mean test PSNR of every method, one marker per experiment, with
    the spread over seeds as error bars and each experiment's Pareto front; returns the per-method means."""
    means = (runs.groupby(["group", "method"], sort=False)
             .agg(train_seconds=("train_seconds", "mean"), psnr=("psnr", "mean"), psnr_std=("psnr", "std"),
                  seeds=("seed", "count")).reset_index())
    fig, ax = plt.subplots(figsize=(width, width * 0.62))
    for i, (group, pts) in enumerate(means.groupby("group", sort=False)):
        color = f"C{i}"
        ax.errorbar(pts["train_seconds"], pts["psnr"], yerr=pts["psnr_std"].fillna(0), fmt=GROUP_MARKERS.get(group, "o"),
                    color=color, ms=5, capsize=2, label=group, lw=0, elinewidth=1)
        front = pareto_front(pts)
        ax.plot(front["train_seconds"], front["psnr"], "-", color=color, lw=1, alpha=0.6)
    ax.set_xscale("log")
    ax.margins(x=0.12, y=0.12)
    ax.set_xlabel("training seconds (log scale; fine-tuning includes its pretraining)")
    ax.set_ylabel("test PSNR (dB), mean ± std over seeds")
    ax.set_title("Speed against accuracy of every trained run (lines: each experiment's Pareto front)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    ax.set_xlim(ax.get_xlim())
    ax.set_ylim(ax.get_ylim())
    place_labels(ax, list(zip(means["train_seconds"], means["psnr"])), list(means["method"]), fontsize=6.5)
    save(fig, out, dpi=dpi)
    return means


def plot_table1_fidelity(rows: pd.DataFrame, out: str | Path, *, dpi: int, width: float) -> None:
    """Our Table 1 rows (``psnr``, ``psnr_std``) against the report's (``seed_psnr``), both in standard PSNR, one
    labelled marker per row; on the diagonal a row matches the report."""
    rows = rows.dropna(subset=["psnr", "seed_psnr"])
    fig, ax = plt.subplots(figsize=(width * 0.55, width * 0.5))
    ax.errorbar(rows["seed_psnr"], rows["psnr"], yerr=rows["psnr_std"].fillna(0) if "psnr_std" in rows else None,
                fmt="s", ms=5, capsize=2, lw=0, elinewidth=1, color="C0", label="ours (mean ± std over seeds)")
    lo = float(min(rows["seed_psnr"].min(), rows["psnr"].min())) - 1
    hi = float(max(rows["seed_psnr"].max(), rows["psnr"].max())) + 1
    ax.plot([lo, hi], [lo, hi], "--", color="0.5", lw=1, label="same as the report")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.xaxis.set_major_locator(MaxNLocator(nbins=6, prune="lower"))   # its first tick would meet the y axis's
    ax.set_xlabel("the report's Table 1 PSNR (dB, standard: its value - 48.13)")
    ax.set_ylabel("this run's PSNR (dB)")
    ax.set_title("Table 1 rows: ours against the report's", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    place_labels(ax, list(zip(rows["seed_psnr"], rows["psnr"])), list(rows["name"]), fontsize=7)
    save(fig, out, dpi=dpi)


def time_to_psnr(log_dirs: dict[str, list[Path]], levels: tuple[float, ...]) -> pd.DataFrame:
    """For each method, the training seconds at which its logged PSNR first reached each level: the held-out views
    (series ``val``) where a run logs them, else the training log (the 2D fit, whose training image is its test);
    the mean over the seeds that reached it, "not reached" when none did."""
    rows = []
    for method, dirs in log_dirs.items():
        row = {"method": method}
        for level in levels:
            times, reached = [], 0
            for d in dirs:
                series = "val" if has_series(d, "val") else "train"
                if not has_series(d, series):
                    continue
                log = read_series(d, series)
                if "train_seconds" not in log:
                    continue
                hit = log[log["psnr"] >= level]
                if not hit.empty:
                    times.append(float(hit["train_seconds"].iloc[0]))
                    reached += 1
            row[f"{level:g} dB"] = (f"{np.mean(times):.0f} s" + (f" ({reached}/{len(dirs)} seeds)"
                                                                 if reached < len(dirs) else "")) if times else \
                "not reached"
        rows.append(row)
    return pd.DataFrame(rows)

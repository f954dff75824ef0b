"""Evaluation of trained NeRF runs on test views: metrics, tables, curves, view grids and GIFs."""
from __future__ import annotations

import math
import time
from pathlib import Path

import imageio.v2 as imageio
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch

from . import metrics
from .config import FieldConfig
from .data import SceneData
from .image2d import to_uint8
from .mlp import count_parameters
from .rays import get_rays
from .render import render_image
from .scenes.cameras import circle_poses
from .tracking import read_log
from .train import load_fields, render_views
from .utils import read_json


def evaluate_run(run_dir: str | Path, test: SceneData, device: torch.device, *, precision: str, chunk: int,
                 max_views: int = 0) -> tuple[dict, dict[str, np.ndarray]]:
    """Render the test views of a trained run; metrics (whole image, and moving/static pixels where masks exist)."""
    coarse, fine, meta = load_fields(run_dir, device)
    idx = list(range(len(test) if max_views == 0 else min(max_views, len(test))))
    t0 = time.perf_counter()
    views = render_views(coarse, fine, meta["field_config"], test, device, precision=precision, chunk=chunk,
                         indices=idx, white_background=test.white_background, grid=meta["grid"])
    render_seconds = time.perf_counter() - t0
    gt = test.images[idx]
    per_view = [metrics.psnr(p, g) for p, g in zip(views["rgb"], gt)]
    result = {"psnr": float(np.mean(per_view)), "ssim": float(np.mean([metrics.ssim(p, g) for p, g in zip(views["rgb"], gt)])),
              "psnr_min_view": float(np.min(per_view)), "views": len(idx),
              "params": sum(count_parameters(m) for m in (coarse, fine) if m is not None),
              "render_seconds_per_view": render_seconds / len(idx)}
    if test.masks is not None:
        masks = test.masks[idx]
        for name, sel in (("moving", masks), ("static", ~masks)):
            # pool squared errors over all selected pixels of all views (a view may have few moving pixels)
            err = np.concatenate([(p[m] - g[m]).reshape(-1) for p, g, m in zip(views["rgb"], gt, sel)])
            result[f"psnr_{name}"] = metrics.mse_to_psnr(float(np.mean(err ** 2))) if err.size else math.nan
            result[f"ssim_{name}"] = float(np.nanmean([metrics.ssim(p, g, mask=m) for p, g, m in zip(views["rgb"], gt, sel)]))
    summary = read_json(Path(run_dir) / "train_summary.json")
    result.update(train_seconds=summary["train_seconds"], ms_per_step=summary["ms_per_step"], steps=summary["steps"],
                  samples_per_ray=summary.get("samples_per_ray", math.nan), sampler=meta["field_config"].sampler)
    return result, views


def write_metrics_table(results: dict[str, dict], csv_path: str | Path, columns: list[str]) -> pd.DataFrame:
    table = pd.DataFrame([{"name": name, **{c: r.get(c, math.nan) for c in columns}} for name, r in results.items()])
    Path(csv_path).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(csv_path, index=False, float_format="%.4f")
    return table


def plot_curves(log_dirs: dict[str, Path], out: str | Path, title: str) -> None:
    """Training loss and PSNR over steps (train batches, and held-out views as markers)."""
    fig, (ax_loss, ax_psnr) = plt.subplots(1, 2, figsize=(11, 4))
    for i, (name, log_dir) in enumerate(log_dirs.items()):
        color = f"C{i}"
        train = read_log(Path(log_dir) / "train.tsv")
        ax_loss.plot(train["step"], train["loss"], color=color, label=name, lw=1)
        ax_psnr.plot(train["step"], train["psnr"], color=color, lw=1, alpha=0.5, label=f"{name} (train rays)")
        val_path = Path(log_dir) / "val.tsv"
        if val_path.is_file():
            val = read_log(val_path)
            ax_psnr.plot(val["step"], val["psnr"], "o-", color=color, ms=4, label=f"{name} (held-out views)")
    ax_loss.set_yscale("log")
    ax_loss.set_xlabel("step")
    ax_loss.set_ylabel("loss (MSE, coarse + fine)")
    ax_psnr.set_xlabel("step")
    ax_psnr.set_ylabel("PSNR (dB)")
    for ax in (ax_loss, ax_psnr):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, out)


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
    _save(fig, out)


def plot_speed_accuracy(results: dict[str, dict], out: str | Path, title: str, x: str = "train_seconds") -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (name, r) in enumerate(results.items()):
        ax.scatter(r[x], r["psnr"], color=f"C{i}", s=30 + 100 * math.sqrt(r["params"] / max(v["params"] for v in results.values())))
        ax.annotate(f"{name} ({r['params'] / 1e3:.0f}k params)", (r[x], r["psnr"]), fontsize=8,
                    xytext=(4, 3), textcoords="offset points")
    ax.set_xlabel(x.replace("_", " "))
    ax.set_ylabel("test PSNR (dB)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, out)


@torch.no_grad()
def render_gif(run_dir: str | Path, reference: SceneData, out: str | Path, *, device: torch.device, precision: str,
               chunk: int, frames: int, resolution: int, times: list[float] | None = None,
               fixed_pose: np.ndarray | None = None, fps: int = 12) -> None:
    """A turntable (static: cameras on a circle) or a time sweep from ``fixed_pose`` (dynamic) as a GIF."""
    coarse, fine, meta = load_fields(run_dir, device)
    cfg: FieldConfig = meta["field_config"]
    coarse.eval()
    if fine is not None:
        fine.eval()
    h = w = resolution
    focal = reference.focal * resolution / reference.W
    if fixed_pose is None:
        radius = float(np.linalg.norm(reference.poses[0][:3, 3]))
        elevation = float(np.degrees(np.arcsin(np.clip(reference.poses[0][2, 3] / radius, -1, 1))))
        poses = circle_poses(frames, radius=radius, elevation_deg=max(elevation, 20.0))
    else:
        poses = [fixed_pose] * frames
    images = []
    for k, pose in enumerate(poses):
        o, d = get_rays(h, w, focal, torch.as_tensor(np.asarray(pose, np.float32)))
        t = None if times is None else float(times[k])
        res = render_image(o.to(device), d.to(device), near=reference.near, far=reference.far, coarse=coarse,
                           fine=fine, times=t, n_coarse=cfg.n_coarse, n_fine=cfg.n_fine, perturb=False,
                           white_background=reference.white_background, precision=precision, chunk=chunk,
                           grid=meta["grid"])
        images.append(to_uint8(res["rgb"].float().cpu().numpy()))
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(out, images, duration=1.0 / fps, loop=0)


def _save(fig, out) -> None:
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)

"""Scores of trained NeRF runs on held-out views: whole frames and, where motion masks exist, moving and static
pixels; and the mean and spread of each score over the seeds of a method. No training code, no plotting."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import torch

from nerfpipe.core.files import read_json
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.data.loader import SceneData
from nerfpipe.data.models import SUMMARY_FILE, load_model
from nerfpipe.image import metrics
from nerfpipe.nerf.model import render_views

# Copied from a run's summary into its metrics: cost and the state of its sampler at the end of training.
SUMMARY_KEYS = ("train_seconds", "ms_per_step", "steps", "samples_per_ray", "grid_fallbacks", "capacity_choice",
                "final_val_opacity", "sampler_seconds", "precision", "stopped_at")


def view_metrics(renders: np.ndarray, gt: np.ndarray, masks: np.ndarray | None = None,
                 perceptual: tuple[str, ...] = (), crop: int = 48) -> dict:
    """PSNR (mean over views), SSIM, the worst view's PSNR; with ``masks`` (N, H, W) also ``psnr_moving`` /
    ``psnr_static`` (squared errors pooled over all selected pixels of all views: a view may have few moving
    pixels) and ``ssim_moving`` / ``ssim_static`` (the SSIM map averaged over the selected pixels).

    ``perceptual``: names of :data:`metrics.PERCEPTUAL`, each the mean over views; with masks also
    ``<name>_moving``, on a ``crop`` x ``crop`` square around each view's moving pixels (``detail``: on the moving
    pixels themselves), over the views that show motion."""
    if renders.shape != gt.shape:
        raise ValueError(f"renders have shape {renders.shape} but the ground truth has shape {gt.shape}")
    per_view = [metrics.psnr(p, g) for p, g in zip(renders, gt)]
    out = {"psnr": float(np.mean(per_view)), "ssim": float(np.mean([metrics.ssim(p, g) for p, g in zip(renders, gt)])),
           "psnr_min_view": float(np.min(per_view)), "worst_view": int(np.argmin(per_view)), "views": len(per_view)}
    if masks is not None:
        for name, sel in (("moving", masks), ("static", ~masks)):
            err = np.concatenate([(p[m] - g[m]).reshape(-1) for p, g, m in zip(renders, gt, sel)])
            out[f"psnr_{name}"] = metrics.mse_to_psnr(float(np.mean(err ** 2))) if err.size else math.nan
            scores = [metrics.ssim(p, g, mask=m) for p, g, m in zip(renders, gt, sel)]
            scores = [s for s in scores if not math.isnan(s)]
            out[f"ssim_{name}"] = float(np.mean(scores)) if scores else math.nan
    if perceptual:
        per_view = [metrics.perceptual(p, g, perceptual, mask=None if masks is None else masks[i],
                                       crop=None if masks is None else metrics.moving_crop(masks[i], *g.shape[:2],
                                                                                           crop))
                    for i, (p, g) in enumerate(zip(renders, gt))]
        for key in dict.fromkeys(k for v in per_view for k in v):
            vals = [v[key] for v in per_view if key in v and not math.isnan(v[key])]
            out[key] = float(np.mean(vals)) if vals else math.nan
    return out


def score_model(model, test: SceneData, device: torch.device, *, precision: str, chunk: int, max_views: int = 0,
                perceptual: tuple[str, ...] = (), crop: int = 48) -> tuple[dict, dict[str, np.ndarray]]:
    """Render the first ``max_views`` test views (0: all) of a loaded model: their metrics (see
    :func:`view_metrics`, with ``render_seconds_per_view``) and the renders."""
    idx = list(range(len(test) if max_views == 0 else min(max_views, len(test))))
    t0 = time.perf_counter()
    views = render_views(model, test, device, precision=precision, chunk=chunk, indices=idx)
    render_seconds = time.perf_counter() - t0
    result = view_metrics(views["rgb"], test.images[idx], None if test.masks is None else test.masks[idx],
                          perceptual, crop)
    result["render_seconds_per_view"] = render_seconds / len(idx)
    return result, views


def reset_peak_rss() -> bool:
    """Start this process's peak resident memory afresh (Linux: ``/proc/self/clear_refs``), so that a stage that
    evaluates several runs one after another reports each run's own peak, not the largest so far; False where the
    system has no such reset (the peak then stays the process's)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return True
    except OSError:
        return False


def evaluate_run(run_dir: str | Path, test: SceneData, device: torch.device, *, precision: str, chunk: int,
                 max_views: int = 0, perceptual: tuple[str, ...] = (), crop: int = 48
                 ) -> tuple[dict, dict[str, np.ndarray]]:
    """Render the test views of a trained run; its metrics (see :func:`view_metrics`) and cost, with the peak
    memory of this evaluation alone (the test views already loaded included)."""
    reset_peak_rss()
    model, _ = load_model(run_dir, device)
    result, views = score_model(model, test, device, precision=precision, chunk=chunk, max_views=max_views,
                                perceptual=perceptual, crop=crop)
    summary = read_json(Path(run_dir) / SUMMARY_FILE)
    result.update(field=model.cfg.field, point_sampler=model.cfg.point_sampler, params=model.parameter_count(),
                  seed=summary["seed"], train_peak_rss_mb=summary.get("peak_rss_mb", math.nan),
                  eval_peak_rss_mb=peak_rss_mb(),
                  **{k: summary.get(k, math.nan) for k in SUMMARY_KEYS if summary.get(k) != ""})
    return result, views

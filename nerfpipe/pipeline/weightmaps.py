"""The weight-map stages as the pipeline runs them (report Secs. 5-6): from the pretrained model of a seed, the
MSE-patch map or the delta map and its moving-region mask, into runs/weightmaps/<kind>-<seed>/ (the arrays the
samplers read and info.json), with their figures and, for the mask, its scores against the true motion."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from nerfpipe.config.finetune import DeltaMapConfig, MSEMapConfig
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.core.params import ConfigError
from nerfpipe.core.runtime import autocast, pick_device, resolve_precision
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import load_model
from nerfpipe.guided.weightmaps import delta_map, mask_scores, mse_weights, threshold_value
from nerfpipe.nerf.model import render_views
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.paths import RunLayout
from nerfpipe.reporting.weightmaps import plot_delta_map, plot_mse_map


@dataclass(frozen=True)
class MapRun:
    """What a weight-map stage reads: the map's knobs and how to load the training frames."""
    map: MSEMapConfig | DeltaMapConfig
    data: SceneLoadConfig


def mse_map(seed: int, cfg: MapRun) -> dict:
    """Sec. 5: the pretrained model's squared error on every training frame, averaged per patch x patch block,
    raised to the exponent, normalised over all training pixels (``weights.npy``)."""
    device = pick_device()
    model, _ = load_model(RunLayout.of("pretrain", cfg.map.model, seed).out, device)
    train = load_split(cfg.data, paths.scene_dir("dynamic"), "train", dynamic=True)
    t0 = time.perf_counter()
    renders = render_views(model, train, device, precision=cfg.map.precision, chunk=cfg.map.chunk)["rgb"]
    weights, stats = mse_weights(renders, train.images, cfg.map.patch, cfg.map.exponent)
    seconds = time.perf_counter() - t0
    out = paths.weightmap_dir("mse", seed)
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "weights.npy", weights.astype(np.float32))
    info = {"model": cfg.map.model, "seed": seed, "patch": cfg.map.patch, "exponent": cfg.map.exponent,
            "frames": len(train), "height": train.H, "width": train.W, **stats, "map_seconds": seconds,
            "peak_rss_mb": peak_rss_mb()}
    write_json(info, out / "info.json")
    plot_mse_map(weights.reshape(len(train), train.H, train.W), train.images,
                 paths.figure_dir("weightmaps") / f"mse-{seed}.png", seed=seed, patch=cfg.map.patch,
                 exponent=cfg.map.exponent)
    print(f"weightmap_mse@{seed}: {stats} in {seconds:.1f} s")
    return info


def delta_mask(seed: int, cfg: MapRun) -> dict:
    """Sec. 6: per training pixel the sum of |dx|_1 of the pretrained D-NeRF's deformation over equally spaced
    points of its ray (``delta.npy``), thresholded into the moving-region mask (``mask.npy``); scored against the
    ground-truth motion masks where the scene has them (``metrics/weightmaps/delta-<seed>.json``)."""
    device = pick_device()
    model, _ = load_model(RunLayout.of("pretrain", cfg.map.model, seed).out, device)
    if not hasattr(model.coarse, "deformation"):
        raise ConfigError(f"weightmaps.delta.model: {cfg.map.model!r} is a {model.cfg.field!r} field, which has no "
                          f"deformation; name a pretrained dnerf model")
    train = load_split(cfg.data, paths.scene_dir("dynamic"), "train", dynamic=True)
    bound = model.cfg.scene_bound if model.cfg.point_sampler == "occupancy" else None
    t0 = time.perf_counter()
    density = model.coarse.density if cfg.map.weighting == "render" else None
    precision = resolve_precision(cfg.map.precision, device)
    with autocast(device, precision):
        delta = delta_map(model.coarse.deformation, train, cfg.map.n_samples, device, bound=bound,
                          chunk=cfg.map.chunk, density=density)
    level = threshold_value(delta, cfg.map.threshold.method, cfg.map.threshold.value)
    mask = delta > level
    seconds = time.perf_counter() - t0
    out = paths.weightmap_dir("delta", seed)
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "delta.npy", delta.astype(np.float32))
    np.save(out / "mask.npy", mask)
    scores = {"threshold": level, "mask_fraction": float(mask.mean())}
    if train.masks is not None:
        scores.update(mask_scores(mask, train.masks))
    info = {"model": cfg.map.model, "seed": seed, "n_samples": cfg.map.n_samples, "weighting": cfg.map.weighting,
            "method": cfg.map.threshold.method, "map_precision": precision, **scores, "map_seconds": seconds,
            "peak_rss_mb": peak_rss_mb()}
    write_json(info, out / "info.json")
    write_json({k: v for k, v in info.items() if isinstance(v, (int, float)) and not isinstance(v, bool)},
               paths.metrics_file("weightmaps", f"delta-{seed}"))
    plot_delta_map(delta.reshape(len(train), train.H, train.W), mask.reshape(len(train), train.H, train.W),
                   train.images, None if train.masks is None else train.masks,
                   paths.figure_dir("weightmaps") / f"delta-{seed}.png", seed=seed, scores=scores)
    iou = scores.get("iou", math.nan)
    print(f"weightmap_delta@{seed}: threshold {level:.4g}, mask {100 * mask.mean():.2f} % of pixels, "
          f"IoU {iou:.3f} in {seconds:.1f} s")
    return info

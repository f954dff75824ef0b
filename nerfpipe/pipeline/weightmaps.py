"""The weight-map stages as the pipeline runs them (report Secs. 5-6): from the pretrained model of a seed, the
MSE-patch map or the delta map and its moving-region mask, into runs/weightmaps/<kind>-<seed>/ (the arrays the
samplers read and info.json), with their figures and, for the mask, its scores against the true motion."""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np
import torch

from nerfpipe.config.finetune import MASK_VARIANTS, DeltaMapConfig, MSEMapConfig, map_factor
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.core.params import ConfigError
from nerfpipe.core.runtime import autocast, pick_device, resolve_precision
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import load_model
from nerfpipe.guided.weightmaps import (
    HIT_OPACITY,
    colour_maps,
    delta_map,
    expand_blocks,
    mask_scores,
    mse_weights,
    occupancy_maps,
    variant_mask,
)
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
    print(f"weightmap_mse (seed {seed}): {stats} in {seconds:.1f} s")
    return info


MAP_LABELS = {"sum": "sum |dx|_1", "render": "render-weighted |dx|_1",
              "occupancy": "occupancy change over time", "colour": "colour variance over time",
              "colour_deviation": "|training colour - median render|"}


def _source_map(source: str, seed: int, cfg: DeltaMapConfig, train, device) -> np.ndarray | dict[str, np.ndarray]:
    """The per-pixel map a mask variant thresholds (:data:`nerfpipe.config.finetune.MASK_VARIANTS`); both colour
    maps at once for either colour source; the occupancy change with the rays' opacity (``opacity``)."""
    if source in ("colour", "colour_deviation"):
        model, _ = load_model(RunLayout.of("pretrain", cfg.colour_model, seed).out, device)
        model.train(False)

        def render(o, d, t):
            return model.render_rays(o, d, near=train.near, far=train.far,
                                     times=None if not model.uses_time else torch.full((o.shape[0], 1), t, device=device),
                                     perturb=False, white_background=train.white_background,
                                     precision=cfg.precision)["coarse"]["rgb"]
        return colour_maps(render, train, np.linspace(0.0, 1.0, cfg.colour_times), device, chunk=cfg.chunk)
    model, _ = load_model(RunLayout.of("pretrain", cfg.model, seed).out, device)
    if not hasattr(model.coarse, "deformation"):
        raise ConfigError(f"weightmaps.delta.model: {cfg.model!r} is a {model.cfg.field!r} field, which has no "
                          f"deformation; name a pretrained dnerf model")
    bound = model.cfg.scene_bound if model.cfg.point_sampler == "occupancy" else None
    density = model.coarse.density if source in ("render", "occupancy") else None
    where = dict(bound=bound, chunk=cfg.chunk)
    with autocast(device, cfg.precision):
        if source != "occupancy":
            return delta_map(model.coarse.deformation, train, cfg.n_samples, device, density=density, **where)
        # each point's opacity over one bin of a ray along an axis of the sampled box ([near, far] without one)
        spacing = (2 * bound if bound is not None else train.far - train.near) / cfg.n_samples
        return occupancy_maps(density, train, cfg.n_samples, device, spacing=spacing,
                              times=np.linspace(0.0, 1.0, cfg.occupancy_times), **where)


def score_masks(seed: int, m: DeltaMapConfig, train, map_frames=None) -> tuple[dict[str, np.ndarray],
                                                                                dict[str, tuple]]:
    """Every variant of ``m.variants`` from the pretrained models of ``seed`` on the training frames ``train``: the
    source maps (N, H*W) by name, and per variant its mask (N, H*W) with its scores (threshold, mask fraction,
    seconds and, where the scene has ground-truth motion, IoU, precision and recall). ``map_frames``: the same
    frames at a width that divides ``train``'s, on which the maps are computed and then expanded to full size."""
    device = pick_device()
    map_frames = train if map_frames is None else map_frames
    factor = train.W // map_frames.W
    if (map_frames.H * factor, map_frames.W * factor) != (train.H, train.W) or len(map_frames) != len(train):
        raise ValueError(f"map frames {len(map_frames)} x {map_frames.H} x {map_frames.W} do not tile the training "
                         f"frames {len(train)} x {train.H} x {train.W}")
    n, size = len(train), train.H * train.W
    maps, seconds = {}, {}
    for source in dict.fromkeys(MASK_VARIANTS[v].source for v in m.variants):
        if source in maps:                  # the colour maps come from one pass of renders
            continue
        t0 = time.perf_counter()
        got = _source_map(source, seed, m, map_frames, device)
        for name, values in (got.items() if isinstance(got, dict) else ((source, got),)):
            values = values.reshape(n, map_frames.H, map_frames.W)
            maps[name] = (expand_blocks(values, factor) if factor > 1 else values).reshape(n, size)
            seconds[name] = time.perf_counter() - t0
    variants = {}
    for name in m.variants:
        variant = MASK_VARIANTS[name]
        t0 = time.perf_counter()
        mask, level = variant_mask(maps[variant.source], train.times, variant, m.threshold.method, m.threshold.value,
                                   opacity=maps.get("opacity"))
        scores = {"threshold": level, "mask_fraction": float(mask.mean()),
                  "seconds": seconds[variant.source] + time.perf_counter() - t0}
        if train.masks is not None:
            scores.update({k: v for k, v in mask_scores(mask, train.masks).items() if k != "mask_fraction"})
        variants[name] = (mask, scores)
    return maps, variants


def delta_mask(seed: int, cfg: MapRun) -> dict:
    """Sec. 6: the moving-region masks of every scored variant (the report's: the sum of |dx|_1 of the pretrained
    D-NeRF's deformation over equally spaced points of each ray, one threshold; and what makes it work), each scored
    against the ground-truth motion masks where the scene has them; the sampler's (``weightmaps.delta.mask``) is
    ``mask.npy``, its map ``delta.npy`` (``metrics/weightmaps/delta-<seed>.json`` holds every variant's scores)."""
    m = dataclasses.replace(cfg.map, precision=resolve_precision(cfg.map.precision, pick_device()))
    factor = map_factor(m, cfg.data.resolution)
    train = load_split(cfg.data, paths.scene_dir("dynamic"), "train", dynamic=True)
    map_frames = (train if factor == 1 else
                  load_split(dataclasses.replace(cfg.data, resolution=m.resolution), paths.scene_dir("dynamic"),
                             "train", dynamic=True))
    n = len(train)
    maps, variants = score_masks(seed, m, train, map_frames)
    mask, chosen = variants[m.mask]
    if not mask.any():
        hits = "" if "opacity" not in maps else (f"; {100 * float((maps['opacity'] > HIT_OPACITY).mean()):.1f} % of "
                                                 f"the rays hit matter (opacity > {HIT_OPACITY})")
        print(f"weightmap_delta (seed {seed}): weightmaps.delta.mask {m.mask!r} marks no pixel{hits}; the delta "
              f"sampler will draw uniformly (its metrics say so: sampler_fallback)")
    out = paths.weightmap_dir("delta", seed)
    out.mkdir(parents=True, exist_ok=True)
    delta = maps[MASK_VARIANTS[m.mask].source].reshape(-1)
    np.save(out / "delta.npy", delta.astype(np.float32))
    np.save(out / "mask.npy", mask.reshape(-1))
    info = {"model": m.model, "seed": seed, "mask": m.mask, "n_samples": m.n_samples, "method": m.threshold.method,
            **({"map_resolution": m.resolution} if factor > 1 else {}),
            "map_precision": m.precision, **chosen, "map_seconds": chosen["seconds"], "peak_rss_mb": peak_rss_mb(),
            "variants": {name: scores for name, (_, scores) in variants.items()}}
    write_json(info, out / "info.json")
    write_json({k: v for k, v in info.items() if k != "map_precision"},
               paths.metrics_file("weightmaps", f"delta-{seed}"))
    plot_delta_map(delta.reshape(n, train.H, train.W), mask.reshape(n, train.H, train.W), train.images,
                   train.masks, paths.figure_dir("weightmaps") / f"delta-{seed}.png", seed=seed, scores=chosen,
                   variant=m.mask, map_label=MAP_LABELS[MASK_VARIANTS[m.mask].source])
    print(f"weightmap_delta (seed {seed}): " + ", ".join(
        f"{name} IoU {s.get('iou', math.nan):.3f} ({100 * s['mask_fraction']:.1f} %, {s['seconds']:.1f} s)"
        for name, (_, s) in variants.items()))
    return info

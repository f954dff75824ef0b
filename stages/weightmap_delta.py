"""Stage weightmap_delta@<seed>: the delta map and moving-region mask of report Sec. 6 from the pretrained D-NeRF
weightmaps.delta.model of that seed: per training pixel the sum of |dx|_1 over equally spaced points of its ray,
thresholded; scored against the ground-truth motion masks where the scene has them (metrics/weightmaps/)."""
from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nerfpipe.cli import stage_main
from nerfpipe.config import ConfigError, load_section
from nerfpipe.config.finetune import DeltaMapConfig
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.data.from_config import load_split
from nerfpipe.model import load_model
from nerfpipe.runs import RunLayout
from nerfpipe.runtime import autocast, pick_device, resolve_precision
from nerfpipe.utils import peak_rss_mb, write_json
from nerfpipe.weightmap_figures import plot_delta_map
from nerfpipe.weightmaps import delta_map, mask_scores, threshold_value


@dataclass(frozen=True)
class DeltaMapRun:
    map: DeltaMapConfig
    data: SceneLoadConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, required=True, help="the seed of the pretrained run")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> DeltaMapRun:
    return DeltaMapRun(load_section(DeltaMapConfig, "weightmaps.delta", params),
                       load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS))


def run(cfg: DeltaMapRun, args) -> None:
    device = pick_device()
    model, _ = load_model(RunLayout.of("pretrain", cfg.map.model, args.seed).out, device)
    if not hasattr(model.coarse, "deformation"):
        raise ConfigError(f"weightmaps.delta.model: {cfg.map.model!r} is a {model.cfg.field!r} field, which has no "
                          f"deformation; name a pretrained dnerf model")
    train = load_split(cfg.data, args.scene, "train", dynamic=True)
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
    out = Path("runs/weightmaps") / f"delta-{args.seed}"
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "delta.npy", delta.astype(np.float32))
    np.save(out / "mask.npy", mask)
    scores = {"threshold": level, "mask_fraction": float(mask.mean())}
    if train.masks is not None:
        scores.update(mask_scores(mask, train.masks))
    info = {"model": cfg.map.model, "seed": args.seed, "n_samples": cfg.map.n_samples,
            "weighting": cfg.map.weighting, "method": cfg.map.threshold.method, "map_precision": precision, **scores,
            "map_seconds": seconds, "peak_rss_mb": peak_rss_mb()}
    write_json(info, out / "info.json")
    write_json({k: v for k, v in info.items() if isinstance(v, (int, float)) and not isinstance(v, bool)},
               Path("metrics/weightmaps") / f"delta-{args.seed}.json")
    plot_delta_map(delta.reshape(len(train), train.H, train.W), mask.reshape(len(train), train.H, train.W),
                   train.images, None if train.masks is None else train.masks,
                   Path("reports/figures/weightmaps") / f"delta-{args.seed}.png", seed=args.seed, scores=scores)
    iou = scores.get("iou", math.nan)
    print(f"weightmap_delta@{args.seed}: threshold {level:.4g}, mask {100 * mask.mean():.2f} % of pixels, "
          f"IoU {iou:.3f} in {seconds:.1f} s")


if __name__ == "__main__":
    stage_main(parser, configure, run)

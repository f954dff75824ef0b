"""Stage weightmap_mse@<seed>: the MSE-patch weight map of report Sec. 5 from the pretrained model
weightmaps.mse.model of that seed: its squared error on every training frame, averaged per patch x patch block,
raised to the exponent, normalised over all training pixels. Figures: the map of a frame and pixels drawn from it."""
from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.finetune import MSEMapConfig
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.data.from_config import load_split
from nerfpipe.model import load_model, render_views
from nerfpipe.runs import RunLayout
from nerfpipe.runtime import pick_device
from nerfpipe.utils import peak_rss_mb, write_json
from nerfpipe.weightmap_figures import plot_mse_map
from nerfpipe.weightmaps import mse_weights


@dataclass(frozen=True)
class MSEMapRun:
    map: MSEMapConfig
    data: SceneLoadConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, required=True, help="the seed of the pretrained run")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> MSEMapRun:
    return MSEMapRun(load_section(MSEMapConfig, "weightmaps.mse", params),
                     load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS))


def run(cfg: MSEMapRun, args) -> None:
    device = pick_device()
    model, _ = load_model(RunLayout.of("pretrain", cfg.map.model, args.seed).out, device)
    train = load_split(cfg.data, args.scene, "train", dynamic=True)
    t0 = time.perf_counter()
    renders = render_views(model, train, device, precision=cfg.map.precision, chunk=cfg.map.chunk)["rgb"]
    weights, stats = mse_weights(renders, train.images, cfg.map.patch, cfg.map.exponent)
    seconds = time.perf_counter() - t0
    out = Path("runs/weightmaps") / f"mse-{args.seed}"
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "weights.npy", weights.astype(np.float32))
    write_json({"model": cfg.map.model, "seed": args.seed, "patch": cfg.map.patch, "exponent": cfg.map.exponent,
                "frames": len(train), "height": train.H, "width": train.W, **stats, "map_seconds": seconds,
                "peak_rss_mb": peak_rss_mb()},
               out / "info.json")
    plot_mse_map(weights.reshape(len(train), train.H, train.W), train.images, Path("reports/figures/weightmaps")
                 / f"mse-{args.seed}.png", seed=args.seed, patch=cfg.map.patch, exponent=cfg.map.exponent)
    print(f"weightmap_mse@{args.seed}: {stats} in {seconds:.1f} s")


if __name__ == "__main__":
    stage_main(parser, configure, run)

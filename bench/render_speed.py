"""Seconds to render one whole view of a trained model, with and without early ray termination (colour queried only
where a sample's render weight reaches ``render.renderer.VISIBLE_WEIGHT``), and how far the pixels move.

    python -m bench.render_speed RUN [RUN ...] [--scene data/scenes/static] [--resolution 400] [--views 3]
                                 [--precision auto] [--chunk 8192] [--out bench/results/render_speed.json]

RUN is a trained run folder (``runs/train_static/planes-0``) or model file. The views are the first --views of the
scene's test split at --resolution (a procedural scene is re-rendered at that size; real data is resized). Every
view is rendered once to warm up, then timed. Prints s/view for both paths, the speed-up, the largest pixel change
and the PSNR of each path against the ground truth; writes them with the machine to --out. Asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from bench.pipeline_time import machine_record
from nerfpipe.core.runtime import pick_device, resolve_precision
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.image import metrics
from nerfpipe.nerf.model import SpeedOptions, render_views

REPO = Path(__file__).resolve().parents[1]


def time_views(model, data, device, precision: str, chunk: int) -> tuple[float, np.ndarray]:
    render_views(model, data, device, precision=precision, chunk=chunk, indices=[0])       # warm-up (kernels)
    start = time.perf_counter()
    rgb = render_views(model, data, device, precision=precision, chunk=chunk)["rgb"]
    return (time.perf_counter() - start) / len(data), rgb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--scene", default=str(REPO / "data/scenes/static"))
    ap.add_argument("--resolution", type=int, default=400)
    ap.add_argument("--views", type=int, default=3)
    ap.add_argument("--precision", default="auto")
    ap.add_argument("--chunk", type=int, default=8192)
    ap.add_argument("--out", default=str(REPO / "bench/results/render_speed.json"))
    args = ap.parse_args()
    device = pick_device()
    precision = resolve_precision(args.precision, device)
    rows = []
    for run in args.runs:
        probe, _ = load_model(run, device)
        data = load_scene(args.scene, "test", resolution=args.resolution, white_background=True,
                          max_frames=args.views, require_time=probe.uses_time)
        result = {"run": run, "field": probe.cfg.field, "views": len(data), "resolution": args.resolution,
                  "precision": precision}
        renders = {}
        for label, early in (("full", False), ("early_termination", True)):
            model, _ = load_model(run, device, replace(SpeedOptions(), early_termination=early))
            seconds, renders[label] = time_views(model, data, device, precision, args.chunk)
            result[f"seconds_per_view_{label}"] = seconds
            result[f"psnr_{label}"] = float(np.mean([metrics.psnr(p, g) for p, g in zip(renders[label], data.images)]))
        result["speedup"] = result["seconds_per_view_full"] / result["seconds_per_view_early_termination"]
        result["max_pixel_change"] = float(np.abs(renders["full"] - renders["early_termination"]).max())
        print(f"{run} ({result['field']}, {args.resolution} px, {precision}): "
              f"{result['seconds_per_view_full']:.2f} -> {result['seconds_per_view_early_termination']:.2f} s/view "
              f"({result['speedup']:.2f}x), largest pixel change {result['max_pixel_change']:.1e}, PSNR "
              f"{result['psnr_full']:.3f} / {result['psnr_early_termination']:.3f} dB", flush=True)
        rows.append(result)
    Path(args.out).write_text(json.dumps({**machine_record(), "torch_threads": torch.get_num_threads(),
                                          "results": rows}, indent=1))


if __name__ == "__main__":
    main()

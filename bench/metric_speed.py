"""Seconds per image pair of each evaluation metric (PSNR, SSIM and the perceptual ones) at 100x100 and 400x400: a
textured image against a blurred copy, the median of --repeats calls after one warm-up. Asserts nothing.

    python -m bench.metric_speed [--sizes 100 400] [--repeats 5] [--json bench/results/metric_speed.json]
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.ndimage import gaussian_filter
from skimage import data, transform

from nerfpipe.core.runtime import configure_runtime
from nerfpipe.image.metrics import PERCEPTUAL_FUNCTIONS, psnr, ssim

METRICS = {"psnr": psnr, "ssim": ssim, **PERCEPTUAL_FUNCTIONS}


def pair(size: int) -> tuple[np.ndarray, np.ndarray]:
    truth = transform.resize(data.astronaut() / 255.0, (size, size), anti_aliasing=True).astype(np.float32)
    return gaussian_filter(truth, sigma=(1.0, 1.0, 0.0)).astype(np.float32), truth


def seconds(fn, pred, target, repeats: int) -> float:
    fn(pred, target)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(pred, target)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 400])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    configure_runtime()
    rows = []
    print(f"{'size':>5} " + " ".join(f"{m:>9}" for m in METRICS) + "   (seconds per image pair)")
    for size in args.sizes:
        pred, target = pair(size)
        row = {"size": size, **{m: seconds(fn, pred, target, args.repeats) for m, fn in METRICS.items()}}
        rows.append(row)
        print(f"{size:>5} " + " ".join(f"{row[m]:>9.4f}" for m in METRICS), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()

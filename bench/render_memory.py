"""Peak resident memory of rendering the static scene's validation views at the default chunk with a fresh
nerf5d_nope, whose occupancy grid starts full (every one of the 96 samples per ray is queried, as after a collapse),
with the renderer's bounded query slices (nerfpipe.nerf.render.batching.MAX_QUERY_ROWS) and without them. Each case runs
in its own process, since peak RSS only grows. Needs data/scenes/static (`dvc repro make_static_scene`).

    python -m bench.render_memory [--views 2]
"""
from __future__ import annotations

import argparse
import subprocess
import sys

import torch

from nerfpipe.config.nerf import member_run
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.core.params import load_params
from nerfpipe.data.from_config import load_split
from nerfpipe.nerf.model import build_model, render_views
from nerfpipe.nerf.render import batching


def measure(bounded: bool, views: int) -> None:
    if not bounded:
        batching.MAX_QUERY_ROWS = 1 << 40
    run = member_run(load_params(), "static", "nerf5d_nope")
    val = load_split(run.data, "data/scenes/static", "val", dynamic=False, max_frames=views)
    torch.manual_seed(0)
    model = build_model(run.field, torch.device("cpu"))
    before = peak_rss_mb()
    render_views(model, val, torch.device("cpu"), precision=run.train.precision, chunk=run.train.chunk)
    print(f"{'bounded' if bounded else 'unbounded'} slices: {views} views of {val.H}x{val.W}, chunk "
          f"{run.train.chunk} rays, grid {model.grid.occupied_fraction:.0%} occupied: peak RSS {before:.0f} -> "
          f"{peak_rss_mb():.0f} MB", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--views", type=int, default=2)
    ap.add_argument("--case", choices=("bounded", "unbounded"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        measure(args.case == "bounded", args.views)
        return
    for case in ("bounded", "unbounded"):
        subprocess.run([sys.executable, "-m", "bench.render_memory", "--views", str(args.views), "--case", case],
                       check=True)


if __name__ == "__main__":
    main()

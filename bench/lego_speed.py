"""The default nerf5d member on the real lego at 400x400: ms per step over the whole run and over its second half,
and test PSNR / SSIM after the same steps, in whichever checkout of nerfpipe is first on the path. Run it in a
checkout of the code before the speed work (45edb5b) and in this one to compare whole runs at equal steps; in this
one ``--lever`` switches bench.levers' toggles (e.g. ``before``). Asserts nothing.

    python -m bench.lego_speed --precision fp32 --out bench/results/lego_speed_avx2.json     # 3000 steps, 1024 rays
    cd OLD_CHECKOUT && PYTHONPATH=. python /path/to/bench/lego_speed.py --precision fp32 --code 45edb5b --out ...
    ONEDNN_PRIMITIVE_CACHE_CAPACITY=1024 python -m bench.lego_speed --precision fp32 --lever before --out ...

It reads the params.yaml of the working directory (run it from the checkout's root) and uses only the API that
both revisions share: a hook's call is ``(ctx)`` now and was ``(step, model, train_seconds)`` then.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import tempfile
from pathlib import Path

from nerfpipe.config.nerf import member_run
from nerfpipe.core.params import load_params
from nerfpipe.core.runtime import configure_runtime, pick_device
from nerfpipe.data.loader import load_scene
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.training.trainer import train_nerf

# bench.time_to_psnr has SHARED and spread() too; not imported, since an old checkout may lack them
SHARED = Path(os.environ.get("NERFPIPE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
LEGO = SHARED / "datasets/nerf_synthetic/lego"


class HalfClock:
    """Training seconds at the middle and at the end of the run, under either hook signature."""
    counts_as_training = False

    def __init__(self, steps: int):
        self.steps, self.seconds = {steps // 2, steps}, {}

    def due(self, step: int) -> bool:
        return step in self.steps

    def __call__(self, *args) -> None:
        step, seconds = (args[0].step, args[0].train_seconds) if len(args) == 1 else (args[0], args[2])
        self.seconds[step] = seconds

    def state(self) -> dict:
        return {}

    def restore(self, state: dict) -> None:
        pass


def lever_options(name: str) -> dict:
    """bench.levers' code paths as trainer options (imported here so that an old checkout never imports
    bench.levers)."""
    from bench.levers import LEVERS, code_options
    pad, inplace, density_only, fraction, every_mult, batch_mult, threads, compiled, fused = LEVERS[name]
    if (fraction, every_mult, batch_mult, threads, compiled) != (1.0, 1, 1, None, False):
        raise SystemExit(f"--lever {name!r}: only the code paths (pad, ReLU, density-only, fused Adam) apply here")
    return code_options(pad, inplace, density_only, fused)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--batch-rays", type=int, default=1024)
    ap.add_argument("--precision", default=None, help="override the params' (the old params fix bf16)")
    ap.add_argument("--test-views", type=int, default=25, help="every (200 / N)-th test view")
    ap.add_argument("--lever", default=None, help="a code toggle of bench.levers (this revision only)")
    ap.add_argument("--code", default="this checkout", help="a label for the row")
    ap.add_argument("--out", default=None, help="append the row to this JSON list")
    args = ap.parse_args()
    if not LEGO.is_dir():
        raise SystemExit(f"bench.lego_speed: {LEGO} not found (set NERFPIPE_SHARED to the folder holding datasets/)")
    configure_runtime()
    options = lever_options(args.lever) if args.lever else {}
    member = member_run(load_params("params.yaml"), "static", "nerf5d")
    load = dict(resolution=400, white_background=True, require_time=False, load_masks=False)
    train = load_scene(LEGO, "train", **load)
    val = load_scene(LEGO, "val", max_frames=1, **load)
    test = load_scene(LEGO, "test", indices=[i * 200 // args.test_views for i in range(args.test_views)], **load)
    cfg = dataclasses.replace(member.train, steps=args.steps, batch_rays=args.batch_rays,
                              precision=args.precision or member.train.precision,
                              eval_every=10 ** 9, checkpoint_every=10 ** 9, log_every=10 ** 9)
    clock = HalfClock(args.steps)
    out = Path(tempfile.mkdtemp(prefix="lego_speed_"))
    summary = train_nerf(member.field, cfg, train, val, out, seed=0, device=pick_device(), progress=False,
                         hooks=(clock,), **options)
    half = args.steps - args.steps // 2
    scores, _ = evaluate_run(out, test, pick_device(), precision=cfg.precision, chunk=cfg.chunk)
    row = {"code": args.code, "lever": args.lever, "steps": args.steps, "batch_rays": args.batch_rays,
           "precision": cfg.precision, "grid_update_every": cfg.grid_update_every,
           "grid_update_fraction": getattr(member.field, "grid_update_fraction", 1.0),     # 45edb5b: every cell
           "ms_per_step": summary.ms_per_step,
           "steady_ms_per_step": (clock.seconds[args.steps] - clock.seconds[args.steps // 2]) / half * 1e3,
           "train_seconds": summary.train_seconds, "psnr": scores["psnr"], "ssim": scores["ssim"],
           "test_views": len(test), "mkl_cbwr": os.environ.get("MKL_CBWR")}
    print(json.dumps(row))
    if args.out:
        path = Path(args.out)
        rows = json.loads(path.read_text()) if path.is_file() else []
        path.write_text(json.dumps([*rows, row], indent=1))


if __name__ == "__main__":
    main()

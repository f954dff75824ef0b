"""Speed levers of the training step, each measured against the same baseline in one run on this machine: ms per
step, rays per second, and test PSNR after the same number of steps (numerics may move; 0.3 dB is the bar).
Every (model, lever) trains in a fresh process, so no lever inherits another's compiled kernels; "before" also
gets oneDNN's default kernel cache (1024), as the code before the levers had.

Levers (see LEVERS): the code paths of nerfpipe.nerf.model.SpeedOptions (padded network batches, in-place ReLU,
grid updates through the density head only) and torch's fused Adam (``fused_adam`` of the trainer; the planes
field's millions of texels gain most), and the options tried and not kept: the grid
re-estimating 1/4 of its cells per update, updating every 32 steps, 4096 rays per step for a quarter of the steps
(learning rate x sqrt(4)), one thread, and `torch.compile` of the MLPs (inductor's C++ backend; where it cannot
compile, the row records the error and the run goes on eagerly). ``ms_per_step`` is the whole run's mean
(compiling included); ``steady_ms_per_step`` times the second half of the run only, which is what a long run
(time to PSNR) pays per step once compiled kernels and oneDNN's caches are warm. Asserts nothing.

    python -m bench.levers [--models nerf5d tnerf dnerf] [--steps 1000] [--batch-rays 1024] [--levers before ...]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import torch

from bench.profile_step import setup
from bench.time_to_psnr import StepClock
from nerfpipe.core.params import load_params
from nerfpipe.core.runtime import configure_runtime, pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.nerf import mlp
from nerfpipe.nerf.model import SpeedOptions
from nerfpipe.training.trainer import train_nerf

ORIGINAL_FORWARD = mlp.MLP.forward

# name: (padded batches, in-place ReLU, density-only grid updates, grid update fraction, grid_update_every x,
#        batch multiplier, threads, torch.compile of every MLP, fused Adam); cumulative from "before" (the code
#        without these levers) to "now".
LEVERS = {
    "before": (False, False, False, 1.0, 1, 1, None, False, False),
    "+pad": (True, False, False, 1.0, 1, 1, None, False, False),
    "+pad+relu_": (True, True, False, 1.0, 1, 1, None, False, False),
    "now (+density-only updates)": (True, True, True, 1.0, 1, 1, None, False, False),
    "now (+fused Adam)": (True, True, True, 1.0, 1, 1, None, False, True),
    "now, grid fraction 1/4": (True, True, True, 0.25, 1, 1, None, False, True),
    "now, grid every 32 steps": (True, True, True, 1.0, 2, 1, None, False, True),
    "now, 4096 rays, 1/4 steps": (True, True, True, 1.0, 1, 4, None, False, True),
    "now, 1 thread": (True, True, True, 1.0, 1, 1, 1, False, True),
    "now, torch.compile": (True, True, True, 1.0, 1, 1, None, True, True),
}


def code_options(pad: bool, inplace: bool, density_only: bool, fused: bool) -> dict:
    """The trainer options of the levers that are code paths (the rest change the run's config)."""
    return {"speed": SpeedOptions(pad_batches=pad, inplace_relu=inplace, density_only_updates=density_only),
            "fused_adam": fused}


def run(params, name: str, lever: str, steps: int, batch_rays: int | None = None) -> dict:
    pad, inplace, density_only, fraction, every_mult, batch_mult, threads, compiled, fused = LEVERS[lever]
    configure_runtime(threads)
    compile_error = None
    if compiled:                        # every MLP's forward through inductor; state_dict keys stay the same
        mlp.MLP.forward = torch.compile(ORIGINAL_FORWARD)
    options = code_options(pad, inplace, density_only, fused)
    member, scene = setup(params, name)
    field = dataclasses.replace(member.field, grid_update_fraction=fraction)
    rays = batch_rays or member.train.batch_rays
    train_cfg = dataclasses.replace(
        member.train, steps=steps // batch_mult, batch_rays=rays * batch_mult,
        lr=member.train.lr * batch_mult ** 0.5, lr_final=member.train.lr_final * batch_mult ** 0.5,
        eval_every=10 ** 9, checkpoint_every=10 ** 9, grid_update_every=member.train.grid_update_every * every_mult)
    device = pick_device()
    train = load_split(member.data, scene, "train", dynamic=field.dynamic)
    val = load_split(member.data, scene, "val", dynamic=field.dynamic, max_frames=1)
    test_cfg = dataclasses.replace(member.data, test_split=params["data"]["dynamic" if field.dynamic else "static"]["test_split"])
    test = load_split(test_cfg, scene, "test", dynamic=field.dynamic)

    def train_timed():
        """Train into a fresh folder, clocking the second half of the run."""
        clock = StepClock((train_cfg.steps // 2, train_cfg.steps))
        out = Path(tempfile.mkdtemp(prefix="lever_"))
        return train_nerf(field, train_cfg, train, val, out, seed=0, device=device, progress=False,
                          hooks=(clock,), **options), clock, out

    try:
        summary, clock, out = train_timed()
    except Exception as exc:           # inductor compiles lazily: without a working C++ compiler the first call fails
        if not compiled:
            raise
        compile_error = f"{type(exc).__name__}: {exc}"
        mlp.MLP.forward = ORIGINAL_FORWARD
        summary, clock, out = train_timed()
    half = train_cfg.steps - train_cfg.steps // 2
    steady_ms = (clock.seconds[train_cfg.steps] - clock.seconds[train_cfg.steps // 2]) / half * 1e3
    res, _ = evaluate_run(out, test, device, precision=train_cfg.precision, chunk=8192)
    return {"model": name, "lever": lever, "steps": train_cfg.steps, "batch_rays": train_cfg.batch_rays,
            "ms_per_step": summary.ms_per_step, "steady_ms_per_step": steady_ms,
            "steady_rays_per_second": train_cfg.batch_rays / steady_ms * 1e3,
            "rays_per_second": train_cfg.batch_rays / summary.ms_per_step * 1e3,
            "train_seconds": summary.train_seconds, "psnr": res["psnr"], "ssim": res["ssim"],
            "psnr_moving": res.get("psnr_moving"), "compile_error": compile_error}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["nerf5d", "tnerf"])
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--batch-rays", type=int, default=None, help="rays per step (default: the params')")
    ap.add_argument("--levers", nargs="+", default=list(LEVERS), choices=list(LEVERS))
    ap.add_argument("--json", default=None)
    ap.add_argument("--one", nargs=2, metavar=("MODEL", "LEVER"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run(load_params(), args.one[0], args.one[1], args.steps, args.batch_rays)))
        return
    rows = []
    print(f"{'model':<7} {'lever':<30} {'steps':>5} {'rays':>5} {'ms/step':>8} {'steady':>7} {'rays/s':>8} "
          f"{'train s':>8} {'PSNR':>6}", flush=True)
    for name in args.models:
        for lever in args.levers:
            env = dict(os.environ, **({"ONEDNN_PRIMITIVE_CACHE_CAPACITY": "1024"} if lever == "before" else {}))
            rays = [] if args.batch_rays is None else ["--batch-rays", str(args.batch_rays)]
            out = subprocess.run([sys.executable, "-m", "bench.levers", "--one", name, lever, "--steps",
                                  str(args.steps), *rays], env=env, check=True, capture_output=True, text=True).stdout
            r = json.loads(out.strip().splitlines()[-1])
            rows.append(r)
            print(f"{name:<7} {lever:<30} {r['steps']:>5} {r['batch_rays']:>5} {r['ms_per_step']:>8.1f} "
                  f"{r['steady_ms_per_step']:>7.1f} {r['rays_per_second']:>8.0f} {r['train_seconds']:>8.1f} "
                  f"{r['psnr']:>6.2f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()

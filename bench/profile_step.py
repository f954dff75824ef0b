"""Where a default training step's time goes, by phase, at the default params (static nerf5d and the dynamic models).

Each model first trains ``--warmup`` steps (so the occupancy grid has pruned as it does in a real run), then
continues ``--steps`` steps from there under torch.profiler; the phases are the ``record_function`` labels of the
trainer, renderer and fields: grid_update, pixel_batch (draw and gather rays), occupancy_samples (points, grid
lookup, selection), encode (positional encodings), mlp (field networks, forward), composite (volume rendering),
backward, optimizer; "other" is the rest of the step (loss, logging arithmetic, Python). Asserts nothing.

    python -m bench.profile_step [--models nerf5d tnerf dnerf] [--warmup 300] [--steps 48] [--precision fp32 bf16]
    python -m bench.profile_step --models nerf5d --warmup 3 --steps 5 --field depth=8 width=256 'skips=[4]' \
        point_sampler=hierarchical n_coarse=64 n_fine=128 fine_network=true     # the report's 5D NeRF
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
import time
from pathlib import Path

import torch
import yaml

from nerfpipe.config.nerf import member_run
from nerfpipe.core import profiling
from nerfpipe.core.params import load_params
from nerfpipe.core.runtime import configure_runtime, pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.training.trainer import train_nerf

PHASES = ("grid_update", "pixel_batch", "occupancy_samples", "encode", "mlp", "composite", "backward", "optimizer")


def setup(params: dict, name: str):
    if name in params["train_static"]["variants"]:
        return member_run(params, "static", name), "data/scenes/static"
    return member_run(params, "dynamic", name), "data/scenes/dynamic"


def profile_model(params: dict, name: str, warmup: int, steps: int, overrides: dict) -> dict:
    run, scene = setup(params, name)
    train_cfg = dataclasses.replace(run.train, **overrides)
    device = pick_device()
    train = load_split(run.data, scene, "train", dynamic=run.field.dynamic)
    val = load_split(run.data, scene, "val", dynamic=run.field.dynamic, max_frames=1)
    work = Path(tempfile.mkdtemp(prefix="profile_"))
    no_eval = dict(eval_every=10 ** 9, checkpoint_every=10 ** 9, log_every=10 ** 9)
    train_nerf(run.field, dataclasses.replace(train_cfg, steps=warmup, **no_eval), train, val, work / "warm",
               seed=0, device=device, progress=False)
    cont = dataclasses.replace(train_cfg, steps=warmup + steps, lr=train_cfg.lr_final, **no_eval)
    with profiling.collect() as totals:
        t0 = time.perf_counter()
        summary = train_nerf(run.field, cont, train, val, work / "prof", seed=0, device=device, progress=False,
                             init_from=work / "warm")
        wall = time.perf_counter() - t0
    per_step = {k: 1e3 * totals.get(k, 0.0) / steps for k in PHASES}
    step_ms = summary.ms_per_step
    per_step["other"] = max(step_ms - sum(per_step.values()), 0.0)
    return {"model": name, "batch_rays": train_cfg.batch_rays, "ms_per_step": step_ms,
            "rays_per_second": train_cfg.batch_rays / step_ms * 1e3, "queries_per_ray": summary.samples_per_ray,
            "phases_ms": per_step, "wall_seconds": wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["nerf5d", "tnerf", "dnerf"])
    ap.add_argument("--warmup", type=int, default=300)
    ap.add_argument("--steps", type=int, default=48)
    ap.add_argument("--batch-rays", type=int, default=None)
    ap.add_argument("--precision", nargs="+", default=[None], metavar="P",
                    help="fp32 / bf16 (several: each model at each; default: the params' own)")
    ap.add_argument("--json", default=None, help="also write the results here")
    ap.add_argument("--field", nargs="+", default=[], metavar="KEY=VALUE",
                    help="field keys (YAML values) over train_static.defaults and pretrain.defaults")
    args = ap.parse_args()
    info = configure_runtime()
    params = load_params()
    for item in args.field:
        key, sep, value = item.partition("=")
        if not sep:
            ap.error(f"--field expects KEY=VALUE, got {item!r}")
        for stage in ("train_static", "pretrain"):
            params[stage]["defaults"][key] = yaml.safe_load(value)
    overrides = {} if args.batch_rays is None else {"batch_rays": args.batch_rays}
    results = []
    print(f"threads={info['threads']} torch={torch.__version__}")
    header = f"{'model':<11} {'prec.':<6} {'rays':>5} {'ms/step':>8} {'rays/s':>8} {'q/ray':>6} " + " ".join(f"{p[:9]:>9}" for p in
                                                                                         (*PHASES, "other"))
    print(header)
    for name in args.models:
        for precision in args.precision:
            r = profile_model(params, name, args.warmup, args.steps,
                              {**overrides, **({"precision": precision} if precision else {})})
            r["precision"] = precision or "params"
            results.append(r)
            print(f"{name:<11} {r['precision']:<6} {r['batch_rays']:>5} {r['ms_per_step']:>8.1f} "
                  f"{r['rays_per_second']:>8.0f} {r['queries_per_ray']:>6.1f} "
                  + " ".join(f"{r['phases_ms'][p]:>9.1f}" for p in (*PHASES, "other")), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()

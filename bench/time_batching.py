"""Mixed-time batches (nerfpipe's default) vs one time per batch (the official D-NeRF code), same everything else.

    python -m bench.time_batching [--models tnerf dnerf] [--steps N] [--out bench_time_batching.json]

Trains each model of params.yaml's `pretrain.models` twice on data/scenes/dynamic (run `dvc repro make_scene@dynamic`
first), with `pretrain.train` as it is except `one_time_per_batch`, in a temporary folder, and prints test PSNR/SSIM
on whole frames and on moving/static pixels. Asserts nothing.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

from nerfpipe.config.nerf import member_run
from nerfpipe.config.scenes import EVAL_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_params, load_section, member_names
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.training.trainer import train_nerf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    ap.add_argument("--models", nargs="+", default=None, help="keys of pretrain.models (default: all)")
    ap.add_argument("--steps", type=int, default=None, help="override pretrain.train.steps")
    ap.add_argument("--out", default=None, help="also write the results as JSON here")
    args = ap.parse_args()
    params = load_params(args.params)
    names = member_names("pretrain.models", params)
    data_cfg = load_section(SceneLoadConfig, "data.dynamic", params, keys=EVAL_LOAD_KEYS)
    if not Path(args.scene).is_dir():
        raise SystemExit(f"{args.scene}: no scene; run `dvc repro make_scene@dynamic` first")
    models = args.models or list(names)
    unknown = [m for m in models if m not in names]
    if unknown:
        raise SystemExit(f"--models {unknown}: not in pretrain.models ({', '.join(names)})")
    runs = {m: member_run(params, "dynamic", m) for m in models}
    if any(r.field is None for r in runs.values()):
        raise SystemExit("a `model: auto` member: name its field to compare batching")
    train_cfg0 = next(iter(runs.values())).train
    train_data = load_split(data_cfg, args.scene, "train", dynamic=True)
    val = load_split(data_cfg, args.scene, "val", dynamic=True, max_frames=train_cfg0.eval_views)
    test = load_split(data_cfg, args.scene, "test", dynamic=True)
    device = pick_device()
    rows = []
    with tempfile.TemporaryDirectory(prefix="nerfpipe_time_batching_") as tmp:
        for name in models:
            for one_time in (False, True):
                train_cfg = dataclasses.replace(train_cfg0, one_time_per_batch=one_time,
                                                steps=args.steps or train_cfg0.steps)
                run = Path(tmp) / f"{name}_{'one' if one_time else 'mixed'}"
                summary = train_nerf(runs[name].field, train_cfg, train_data, val, run, seed=0, device=device)
                res, _ = evaluate_run(run, test, device, precision=train_cfg.precision, chunk=train_cfg.chunk)
                rows.append({"model": name, "batches": "one time" if one_time else "mixed times",
                             "steps": train_cfg.steps, "train_seconds": summary.train_seconds,
                             **{k: res[k] for k in ("psnr", "ssim", "psnr_moving", "psnr_static") if k in res}})
                print(json.dumps(rows[-1]), flush=True)
    print(f"\n{'model':<7} {'batches':<12} {'psnr':>6} {'moving':>7} {'static':>7} {'ssim':>6} {'seconds':>8}")
    for r in rows:
        print(f"{r['model']:<7} {r['batches']:<12} {r['psnr']:>6.2f} {r.get('psnr_moving', float('nan')):>7.2f} "
              f"{r.get('psnr_static', float('nan')):>7.2f} {r['ssim']:>6.3f} {r['train_seconds']:>8.0f}")
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()

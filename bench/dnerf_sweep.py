"""One knob of a D-NeRF swept at the default budget: the pipeline's D-NeRF (pretrain.models.<--model>, its
pretrain.train budget, the procedural dynamic scene of data/scenes/dynamic) trained with field knob --knob at each
of --values and scored on the test frames, per seed.

    dvc repro make_dynamic_scene && python -m bench.dnerf_sweep [--knob time_freqs] [--values 10 6 4 2]
        [--model dnerf] [--seeds 0 1] [--out bench/results/dnerf_<knob>.json]

time_freqs: the report's (and the official code's) 10 let the deformation change faster than the training frames
are spaced, and the test frames fall between them (the default --values are for this knob; any other knob needs
its own, e.g. --knob deform_width --values 32 64 128). Asserts nothing; prints one line per run and the mean per
value.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

import numpy as np

from nerfpipe.config.nerf import FieldConfig, member_run
from nerfpipe.core.params import build, load_params
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.training.trainer import train_nerf

from .time_to_psnr import yaml_value

REPO = Path(__file__).resolve().parents[1]
SCENE = REPO / "data/scenes/dynamic"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="dnerf", help="a D-NeRF member of pretrain.models")
    ap.add_argument("--knob", default="time_freqs", help="a D-NeRF field knob (time_freqs, deform_width, ...)")
    ap.add_argument("--values", nargs="+", type=yaml_value, default=None,
                    help="YAML values (default for time_freqs: 10 6 4 2)")
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--out", default=None, help="default bench/results/dnerf_<knob>.json")
    args = ap.parse_args()
    out = Path(args.out or REPO / f"bench/results/dnerf_{args.knob}.json")
    if args.values is None:
        if args.knob != "time_freqs":
            raise SystemExit(f"--values: required for --knob {args.knob} (the default 10 6 4 2 is for time_freqs)")
        args.values = [10, 6, 4, 2]
    params = load_params(REPO / "params.yaml")
    member = member_run(params, "dynamic", args.model)
    if member.field is None or member.field.field != "dnerf":
        raise SystemExit(f"pretrain.models.{args.model}: not a D-NeRF member (field: dnerf)")
    knobs = [f.name for f in dataclasses.fields(member.field) if f.name != "field"]
    if args.knob not in knobs:
        raise SystemExit(f"--knob {args.knob!r}: not a field knob; allowed: {', '.join(knobs)}")
    # built like a params.yaml member, so a value out of the knob's range is refused before any training
    fields = {value: build(FieldConfig, {**dataclasses.asdict(member.field), args.knob: value},
                           f"--values for pretrain.models.{args.model}") for value in args.values}
    if not (SCENE / "transforms_train.json").is_file():
        raise SystemExit(f"{SCENE}: no scene; run `dvc repro make_dynamic_scene` first")
    train_cfg = dataclasses.replace(member.train, checkpoint_every=10 ** 9)     # the final weights only
    device = pick_device()
    train = load_split(member.data, SCENE, "train", dynamic=True)
    val = load_split(member.data, SCENE, "val", dynamic=True, max_frames=train_cfg.eval_views)
    test_cfg = dataclasses.replace(member.data, test_split=params["data"]["dynamic"]["test_split"])
    test = load_split(test_cfg, SCENE, "test", dynamic=True)
    rows = []
    for value, field in fields.items():
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as work:
                summary = train_nerf(field, train_cfg, train, val, work, seed=seed, device=device, progress=False)
                scores, _ = evaluate_run(work, test, device, precision=train_cfg.precision, chunk=train_cfg.chunk)
            row = {args.knob: value, "seed": seed, "psnr": scores["psnr"], "ssim": scores["ssim"],
                   "psnr_moving": scores.get("psnr_moving"), "psnr_static": scores.get("psnr_static"),
                   "params": scores["params"], "train_seconds": summary.train_seconds}
            rows.append(row)
            print(json.dumps(row), flush=True)
    for value in args.values:
        sel = [r for r in rows if r[args.knob] == value]
        print(f"{args.knob} {value}: PSNR {np.mean([r['psnr'] for r in sel]):.2f} dB, SSIM "
              f"{np.mean([r['ssim'] for r in sel]):.4f}, moving {np.mean([r['psnr_moving'] for r in sel]):.2f} dB, "
              f"static {np.mean([r['psnr_static'] for r in sel]):.2f} dB over seeds {args.seeds}")
    out.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()

"""Run the pipeline on the real data in ../shared/datasets, in a temporary copy of the repo, through params only.

    python -m bench.real_data lego --steps 12000 --resolution 200 --lr 4e-3 --n-coarse 128   # static nerf5d
    python -m bench.real_data dnerf_lego --steps 2500 --resolution 100   # dnerf/lego (val as test), T-NeRF and D-NeRF
    python -m bench.real_data dnerf_lego_finetune --steps 1000 --resolution 100 --n-coarse 96 --lr 4e-3 --max-views 0
        # ... pretrained, then fine-tuned with the uniform / mse / delta samplers (2 seeds; the report's comparisons)

It edits a copy's params.yaml exactly as a user would (data.static/dynamic.source pointing at the real scene),
runs `dvc repro` of the evaluation stage, and prints the metrics JSON (and where the copy is). Asserts nothing.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from bench.in_copy import prepare, repro, set_key

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NERFPIPE_SHARED", REPO.parent / "shared")) / "datasets"


def profile(name: str, args) -> tuple[dict, list[str]]:
    field = dict(depth=args.depth, width=args.width, skips=[], xyz_freqs=10, dir_freqs=4,
                 n_coarse=args.n_coarse, n_fine=0 if args.sampler == "occupancy" else args.n_fine,
                 point_sampler=args.sampler)
    train = dict(steps=args.steps, batch_rays=args.batch_rays, lr=args.lr, lr_final=args.lr / 10,
                 precision=args.precision,
                 eval_every=max(args.steps // 6, 1), eval_views=2, checkpoint_every=max(args.steps // 10, 1))
    ev = dict(max_views=args.max_views, gif_frames=24, gif_resolution=min(args.resolution, 100))
    if name == "lego":
        return ({"data.static": dict(source=str(SHARED / "nerf_synthetic/lego"), resolution=args.resolution,
                                     test_split="test"),
                 "train_static.train": train, "train_static.defaults": field,
                 "train_static.variants": {"nerf5d": {"field": "nerf5d"}},
                 "eval_static": ev}, ["eval_static"])
    if name == "dnerf_lego":
        return ({"data.dynamic": dict(source=str(SHARED / "dnerf/lego"), resolution=args.resolution,
                                      test_split="val"),
                 "pretrain.train": train, "pretrain.defaults": field,   # params' own tnerf / dnerf entries
                 "eval_pretrain": ev}, ["eval_pretrain"])
    if name == "dnerf_lego_finetune":       # the report's two sampler comparisons on the real scene
        overrides, _ = profile("dnerf_lego", args)
        seeds = list(range(args.seeds))
        return ({**overrides, "pretrain.seeds": seeds,
                 # no model is `auto` here: one capacity candidate per group keeps the sizing stages out of the way
                 "capacity.static.candidates": {"default": {}}, "capacity.dynamic.candidates": {"default": {}}, "finetune.seeds": seeds,
                 "finetune.start_seeds": [0],    # every run from the pretrained seed 0, as this profile did
                 "finetune.eval_at": args.eval_at,
                 "eval_finetune": {"precision": args.precision, "chunk": 8192, "max_views": args.max_views}},
                ["eval_finetune"])
    raise SystemExit(f"unknown profile {name!r}; allowed: lego, dnerf_lego, dnerf_lego_finetune")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("profile", choices=["lego", "dnerf_lego", "dnerf_lego_finetune"])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--resolution", type=int, default=200)
    ap.add_argument("--depth", type=int, default=4)
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--n-coarse", type=int, default=32)
    ap.add_argument("--n-fine", type=int, default=64)
    ap.add_argument("--lr", type=float, default=5e-4)
    ap.add_argument("--batch-rays", type=int, default=1024)
    ap.add_argument("--precision", choices=["auto", "fp32", "bf16"], default="auto")
    ap.add_argument("--sampler", choices=["hierarchical", "occupancy"], default="occupancy",
                    help="occupancy: n_coarse samples over the scene box, empty cells skipped; n_fine is ignored")
    ap.add_argument("--max-views", type=int, default=25, help="test views to score (0 = all)")
    ap.add_argument("--seeds", type=int, default=2, help="dnerf_lego_finetune: pretrained and fine-tuned seeds")
    ap.add_argument("--eval-at", type=float, nargs="+", default=[1.4, 1.7, 2.0],
                    help="dnerf_lego_finetune: evaluation steps as multiples of --steps")
    ap.add_argument("--workdir", default=None, help="keep the copy here instead of a temporary folder")
    args = ap.parse_args()
    if not SHARED.is_dir():
        raise SystemExit(f"real datasets not found at {SHARED}")
    overrides, targets = profile(args.profile, args)

    def edit(params: dict) -> None:
        for key, value in overrides.items():
            # sections are edited key by key; member lists (variants, candidates) are replaced whole
            set_key(params, key, value, merge=key.rsplit(".", 1)[-1] not in ("variants", "candidates"))

    work = prepare(args.workdir, args.profile, edit)
    t0 = time.perf_counter()
    repro(work, *targets)
    wall = time.perf_counter() - t0
    stage = {"lego": "static", "dnerf_lego": "pretrain", "dnerf_lego_finetune": "finetune"}[args.profile]
    out = {p.stem: json.loads(p.read_text()) for p in sorted((work / "metrics" / stage).glob("*.json"))}
    print(json.dumps({"profile": args.profile, "args": vars(args), "wall_seconds": wall, "metrics": out}, indent=2))
    print(f"outputs in {work}")


if __name__ == "__main__":
    main()

"""The margin of tests/test_dynamic.py's time-aware test, measured: the test's own recipe (the default scene's
moving part and motion at 48 px, small fields, fp32) trained for several seeds; per seed the moving-pixel PSNR of a
static NeRF, T-NeRF and D-NeRF and the gaps. The test asserts half the smallest gap seen here. Asserts nothing.

    python -m bench.time_aware_margin [--seeds 0 1 2 3 4] [--json bench/results/time_aware_margin.json]
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import torch

from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.data.loader import load_scene
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.scenes.writer import write_procedural_scene
from nerfpipe.training.trainer import train_nerf

# the default dynamic scene's moving part and motion (params.yaml data.dynamic), smaller
SCENE = dict(dynamic=True, resolution=48, n_train=60, n_val=2, n_test=3, seed=1, supersample=1, arm="bucket",
             motion={"profile": "ramp", "amplitude_deg": 40.0, "cycles": 1.0})
TRAIN = NeRFTrainConfig(steps=1200, batch_rays=512, lr=4e-3, lr_final=4e-4, precision="fp32", eval_every=10_000,
                        grid_update_every=8)
_COMMON = dict(depth=3, width=64, skips=(), xyz_freqs=6, dir_freqs=2, n_coarse=64, n_fine=0,
               point_sampler="occupancy", grid_resolution=48)
FIELDS = {"static": FieldConfig(field="nerf5d", **_COMMON),
          "tnerf": FieldConfig(field="tnerf", time_freqs=4, **_COMMON),
          "dnerf": FieldConfig(field="dnerf", time_freqs=4, deform_depth=3, deform_width=64, deform_skips=(),
                               **_COMMON)}


def write_scene(out: Path) -> Path:
    write_procedural_scene(out, progress=False, **SCENE)
    return out


def moving_psnrs(scene: Path, work: Path, seed: int) -> dict[str, float]:
    """Moving-pixel PSNR on the test frames of each of :data:`FIELDS` trained with :data:`TRAIN`."""
    cpu = torch.device("cpu")
    train, val, test = (load_scene(scene, split, require_time=True) for split in ("train", "val", "test"))
    out = {}
    for name, field in FIELDS.items():
        train_nerf(field, TRAIN, train, val, work / f"{name}-{seed}", seed=seed, device=cpu, progress=False)
        out[name] = evaluate_run(work / f"{name}-{seed}", test, cpu, precision="fp32", chunk=4096)[0]["psnr_moving"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scene = write_scene(Path(tmp) / "scene")
        for seed in args.seeds:
            m = moving_psnrs(scene, Path(tmp), seed)
            rows.append({"seed": seed, **m, "tnerf_gap": m["tnerf"] - m["static"], "dnerf_gap": m["dnerf"] - m["static"]})
            print(f"seed {seed}: static {m['static']:.2f}, tnerf {m['tnerf']:.2f} ({rows[-1]['tnerf_gap']:+.2f}), "
                  f"dnerf {m['dnerf']:.2f} ({rows[-1]['dnerf_gap']:+.2f}) dB moving pixels", flush=True)
    smallest = min(min(r["tnerf_gap"], r["dnerf_gap"]) for r in rows)
    print(f"smallest gap {smallest:+.2f} dB over seeds {args.seeds}; the test's margin: half of it")
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "smallest_gap_db": smallest}, indent=2))


if __name__ == "__main__":
    main()

"""Every moving-region mask variant of ``weightmaps.delta`` scored on the pretrained models of each seed, not only
``finetune.start_seeds``' (which the pipeline's weightmap_delta stages score): the default mask is chosen by its IoU
over all of them. Needs the pretrained runs (``dvc repro pretrain``). Asserts nothing.

    python -m bench.mask_seeds [--seeds 0 1] [--json bench/results/mask_seeds.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from bench.pipeline_time import machine_record
from nerfpipe.config.finetune import DeltaMapConfig
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_params, load_section
from nerfpipe.core.runtime import configure_runtime, pick_device, resolve_precision
from nerfpipe.data.from_config import load_split
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.weightmaps import score_masks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, nargs="*", help="pretrained seeds (default: pretrain.seeds)")
    ap.add_argument("--json", type=Path, default=Path("bench/results/mask_seeds.json"))
    args = ap.parse_args()
    configure_runtime()
    params = load_params()
    m = load_section(DeltaMapConfig, "weightmaps.delta", params)
    m = dataclasses.replace(m, precision=resolve_precision(m.precision, pick_device()))
    train = load_split(load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS),
                       paths.scene_dir("dynamic"), "train", dynamic=True)
    seeds = args.seeds if args.seeds is not None else params["pretrain"]["seeds"]
    rows = []
    for seed in seeds:
        _, variants = score_masks(seed, m, train)
        for name, (_, scores) in variants.items():
            rows.append({"seed": seed, "variant": name, **scores})
            print(f"seed {seed} {name:22s} IoU {scores.get('iou', float('nan')):.3f} precision "
                  f"{scores.get('precision', float('nan')):.3f} recall {scores.get('recall', float('nan')):.3f} "
                  f"mask {100 * scores['mask_fraction']:.1f} % {scores['seconds']:.1f} s")
    print("mean IoU over the seeds:")
    for name in m.variants:
        ious = [r["iou"] for r in rows if r["variant"] == name and "iou" in r]
        print(f"  {name:22s} {np.mean(ious):.3f} (min {np.min(ious):.3f})" if ious else f"  {name}: no ground truth")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps({"machine": machine_record(), "precision": m.precision, "mask": m.mask,
                                     "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()

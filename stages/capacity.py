"""Stage capacity_<group>@<candidate>: right-sizing. Train the member capacity.<group>.member with one candidate's
overrides (depth, width, PE frequencies, samples per ray, grid resolution, ...) for capacity.steps steps and score
it on all validation views (the test views stay unseen until the final evaluation):
metrics/capacity/<group>-<candidate>.json (PSNR, SSIM, parameters, seconds, memory)."""
from __future__ import annotations

import argparse
import dataclasses
import tempfile
from dataclasses import dataclass
from pathlib import Path

from nerfpipe.capacity import candidate_record
from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.nerf import TRAINING_GROUPS, CapacityConfig, FieldConfig, NeRFTrainConfig, candidate_field
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluate import evaluate_run
from nerfpipe.runtime import pick_device
from nerfpipe.train import train_nerf
from nerfpipe.utils import write_json


@dataclass(frozen=True)
class CapacityRun:
    field: FieldConfig
    train: NeRFTrainConfig
    data: SceneLoadConfig
    probe: CapacityConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    ap.add_argument("--candidate", required=True, help="a key of capacity.<group>.candidates")
    return ap


def configure(params, args) -> CapacityRun:
    g = TRAINING_GROUPS[args.group]
    return CapacityRun(candidate_field(params, args.group, args.candidate),
                       load_section(NeRFTrainConfig, f"{g.stage}.train", params),
                       load_section(SceneLoadConfig, g.data_key, params, keys=TRAIN_LOAD_KEYS),
                       load_section(CapacityConfig, "capacity", params, keys=("steps", "seed")))


def run(cfg: CapacityRun, args) -> None:
    scene, dynamic = TRAINING_GROUPS[args.group].scene, cfg.field.dynamic
    train_cfg = dataclasses.replace(cfg.train, steps=cfg.probe.steps, eval_every=cfg.probe.steps,
                                    checkpoint_every=cfg.probe.steps)
    train = load_split(cfg.data, scene, "train", dynamic=dynamic)
    monitor = load_split(cfg.data, scene, "val", dynamic=dynamic, max_frames=train_cfg.eval_views)
    val = load_split(cfg.data, scene, "val", dynamic=dynamic)     # model selection on held-out views, never on test
    device = pick_device()
    with tempfile.TemporaryDirectory() as work:     # only the scores are kept
        summary = train_nerf(cfg.field, train_cfg, train, monitor, work, seed=cfg.probe.seed, device=device,
                             progress=False)
        scores, _ = evaluate_run(work, val, device, precision=train_cfg.precision, chunk=train_cfg.chunk)
    record = candidate_record(args.group, args.candidate, cfg.field, scores, summary, cfg.probe.steps)
    write_json(record, Path("metrics/capacity") / f"{args.group}-{args.candidate}.json")
    print(f"capacity {args.group}-{args.candidate}: {scores['psnr']:.2f} dB, {scores['params']} params, "
          f"{summary.train_seconds:.1f} s")


if __name__ == "__main__":
    stage_main(parser, configure, run)

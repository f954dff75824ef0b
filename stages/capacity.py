"""Stage capacity_<group>@<candidate>: right-sizing. Train the member capacity.<group>.member with one candidate's
overrides (depth, width, PE frequencies, samples per ray, grid resolution, ...) for capacity.steps steps and score
it on capacity.val_views validation views spread over the split (0: all); the test views stay unseen until the
final evaluation:
metrics/capacity/<group>-<candidate>.json (PSNR, SSIM, parameters, seconds, memory)."""
from __future__ import annotations

import argparse

from nerfpipe.config.nerf import TRAINING_GROUPS, CapacityConfig, candidate_field, group_train
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_section
from nerfpipe.pipeline.capacity import CapacityRun, capacity_candidate
from nerfpipe.pipeline.cli import stage_main


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    ap.add_argument("--candidate", required=True, help="a key of capacity.<group>.candidates")
    return ap


def configure(params, args) -> CapacityRun:
    return CapacityRun(candidate_field(params, args.group, args.candidate), group_train(params, args.group),
                       load_section(SceneLoadConfig, TRAINING_GROUPS[args.group].data_key, params, keys=TRAIN_LOAD_KEYS),
                       load_section(CapacityConfig, "capacity", params, keys=("steps", "seed", "val_views")))


def run(cfg: CapacityRun, args) -> None:
    capacity_candidate(args.group, args.candidate, cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

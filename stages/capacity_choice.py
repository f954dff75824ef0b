"""Stage capacity_choice: per scene, the candidate with the fewest parameters whose validation PSNR is within
capacity.tolerance_db of the best: runs/capacity/<group>.json, one member file per training member
(runs/capacity/members/<stage>/<member>.json: the choice for `model: auto` members, a constant marker for the
others), the table reports/tables/capacity.csv and the chart reports/figures/capacity/capacity.png."""
from __future__ import annotations

import argparse

from nerfpipe.config.nerf import TRAINING_GROUPS, CapacityConfig
from nerfpipe.core.params import load_section, member_names
from nerfpipe.pipeline.capacity import CapacityChoice, choose_capacity
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.members import auto_flags


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> CapacityChoice:
    return CapacityChoice(load_section(CapacityConfig, "capacity", params, keys=("tolerance_db",)).tolerance_db,
                          {g: member_names(f"capacity.{g}.candidates", params) for g in TRAINING_GROUPS},
                          auto_flags(params))


def run(cfg: CapacityChoice, args) -> None:
    choose_capacity(cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage capacity_choice: per scene, the candidate with the fewest parameters whose validation PSNR is within
capacity.tolerance_db of the best: runs/capacity/<group>.json, one member file per training member
(runs/capacity/members/<stage>/<member>.json: the choice for `model: auto` members, a constant marker for the
others), the table reports/tables/capacity.csv and the chart reports/figures/capacity/capacity.png."""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import pandas as pd

from nerfpipe.capacity import CHOICE_DIR, auto_flags, choose, write_member_files
from nerfpipe.capacity_figures import plot_capacity
from nerfpipe.cli import stage_main
from nerfpipe.config import load_section, member_names
from nerfpipe.config.nerf import TRAINING_GROUPS, CapacityConfig
from nerfpipe.utils import read_json, write_json


@dataclass(frozen=True)
class Choice:
    tolerance_db: float
    candidates: dict[str, tuple[str, ...]]
    auto: Mapping[str, Mapping[str, bool]]    # per training stage, its members and which are `model: auto`


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> Choice:
    return Choice(load_section(CapacityConfig, "capacity", params, keys=("tolerance_db",)).tolerance_db,
                  {g: member_names(f"capacity.{g}.candidates", params) for g in TRAINING_GROUPS}, auto_flags(params))


def run(cfg: Choice, args) -> None:
    rows = [read_json(Path("metrics/capacity") / f"{g}-{c}.json") for g, names in cfg.candidates.items() for c in names]
    table = pd.DataFrame(rows)
    choices = {}
    for group, grp in table.groupby("group", sort=False):
        pick = choose(grp, cfg.tolerance_db)
        choices[group] = pick
        write_json({"group": group, "choice": pick["candidate"], "tolerance_db": cfg.tolerance_db,
                    "best": grp.loc[grp["psnr"].idxmax(), "candidate"], "psnr": pick["psnr"], "params": pick["params"],
                    "field_config": pick["field_config"]}, CHOICE_DIR / f"{group}.json")
    auto = write_member_files(cfg.auto, choices)
    table["chosen"] = [choices[g]["candidate"] == c for g, c in zip(table["group"], table["candidate"])]
    Path("reports/tables").mkdir(parents=True, exist_ok=True)
    table.drop(columns="field_config").to_csv("reports/tables/capacity.csv", index=False, float_format="%.4f")
    plot_capacity(table, cfg.tolerance_db, Path("reports/figures/capacity") / "capacity.png")
    print(table.drop(columns="field_config").to_string(index=False))
    print("capacity choice: " + ", ".join(f"{g} {p['candidate']}" for g, p in choices.items())
          + (f"; trained by {', '.join(auto)}" if auto else "; no member is `model: auto`"))


if __name__ == "__main__":
    stage_main(parser, configure, run)

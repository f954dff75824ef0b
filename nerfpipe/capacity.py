"""Right-sizing ("model no more than a scene needs"): candidate model sizes trained for one short budget, and the
one with the fewest parameters whose validation PSNR is within ``capacity.tolerance_db`` of the best.

A training member ``{model: auto}`` trains that choice. Every training run depends on its own member file
``runs/capacity/members/<stage>/<member>.json``, written by ``capacity_choice`` for every member: the chosen field
for an auto member, a constant marker for the others. So a new choice retrains only the auto members: the other
files come out byte-identical and DVC reruns nothing under them.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import pandas as pd

from .config.core import ConfigError, member_names, section
from .config.nerf import TRAINING_GROUPS, FieldConfig, is_auto
from .model import config_from_dict, config_to_dict
from .utils import read_json, write_json

CHOICE_DIR = Path("runs/capacity")




def choose(candidates: pd.DataFrame, tolerance_db: float) -> dict:
    """The row with the fewest ``params`` among those with ``psnr`` >= best - ``tolerance_db`` (ties: faster)."""
    best = float(candidates["psnr"].max())
    good = candidates[candidates["psnr"] >= best - tolerance_db]
    return good.sort_values(["params", "train_seconds"]).iloc[0].to_dict()


def member_file(stage: str, member: str, root: str | Path = ".") -> Path:
    return Path(root) / CHOICE_DIR / "members" / stage / f"{member}.json"


def auto_flags(params: Mapping) -> dict[str, dict[str, bool]]:
    """Per training stage, its members and whether each is ``{model: auto}``."""
    return {g.stage: {name: is_auto(section(params, f"{g.stage}.{g.members}.{name}"))
                      for name in member_names(f"{g.stage}.{g.members}", params)} for g in TRAINING_GROUPS.values()}


def write_member_files(flags: Mapping[str, Mapping[str, bool]], choices: Mapping[str, dict],
                       root: str | Path = ".") -> list[str]:
    """One file per member of both training stages (``flags``: :func:`auto_flags`): the chosen field for auto
    members, a constant marker for the others. Returns the auto members written."""
    auto = []
    for group, g in TRAINING_GROUPS.items():
        folder = member_file(g.stage, "x", root).parent
        folder.mkdir(parents=True, exist_ok=True)
        for stale in folder.glob("*.json"):
            stale.unlink()
        for name, auto_member in flags[g.stage].items():
            record = {"stage": g.stage, "member": name, "auto": False}
            if auto_member:
                pick = choices[group]
                record.update(auto=True, group=group, choice=pick["candidate"], psnr=pick["psnr"],
                              params=pick["params"], field_config=pick["field_config"])
                auto.append(f"{g.stage}.{g.members}.{name}")
            write_json(record, member_file(g.stage, name, root))
    return auto


def chosen_field(stage: str, member: str, root: str | Path = ".") -> tuple[FieldConfig, str]:
    """The field an auto member trains and the candidate's name, from its member file."""
    path = member_file(stage, member, root)
    if not path.exists():
        raise FileNotFoundError(f"{path}: missing; `{stage}.{member}: {{model: auto}}` trains the capacity stage's "
                                f"choice: run `dvc repro capacity_choice` first")
    record = read_json(path)
    if not record.get("auto"):
        raise ConfigError(f"{path}: {stage} member {member!r} is not `model: auto` in this file; rerun "
                          f"capacity_choice (dvc repro does) after editing the members")
    return config_from_dict(record["field_config"]), record["choice"]


def candidate_record(group: str, candidate: str, field: FieldConfig, scores: Mapping, summary, steps: int) -> dict:
    """The metrics file of one candidate: scores on the validation views, size, speed and the field it trained."""
    keep = ("psnr", "ssim", "params", "render_seconds_per_view", "eval_peak_rss_mb")
    return {"group": group, "candidate": candidate, **{k: scores[k] for k in keep if k in scores},
            "train_seconds": summary.train_seconds, "ms_per_step": summary.ms_per_step,
            "samples_per_ray": summary.samples_per_ray, "steps": steps, "train_peak_rss_mb": summary.peak_rss_mb,
            "field_config": config_to_dict(field)}

"""Members of the training stages as the pipeline runs them: a run ``<member>-<seed>`` trained into its layout, and
the capacity stage's member files.

A training member ``{model: auto}`` trains the capacity stage's choice. Every training run depends on its own member
file ``runs/capacity/members/<stage>/<member>.json``, written by ``capacity_choice`` for every member: the chosen
field for an auto member, a constant marker for the others. So a new choice retrains only the auto members: the
other files come out byte-identical and DVC reruns nothing under them.
"""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Mapping

from nerfpipe.config.nerf import TRAINING_GROUPS, FieldConfig, MemberRun, is_auto
from nerfpipe.core.files import read_json, write_json
from nerfpipe.core.params import ConfigError, member_names, section
from nerfpipe.core.provenance import running_code_digest
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import SUMMARY_FILE, config_from_dict
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.paths import CHOICE_DIR, RunLayout
from nerfpipe.training.trainer import TrainSummary, train_nerf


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



def train_member(group: str, name: str, seed: int, run: MemberRun) -> TrainSummary:
    """Run ``<name>-<seed>`` of a training group's stage: load its scene, train into the run's layout, drop the resume
    checkpoints once the outputs are written. ``run.field`` None: the member is ``{model: auto}`` and trains the
    capacity stage's choice (recorded in the summary as ``capacity_choice``)."""
    stage = TRAINING_GROUPS[group].stage
    layout = RunLayout.of(stage, name, seed)
    field, choice = (run.field, "") if run.field is not None else chosen_field(stage, name)
    scene = paths.scene_dir(group)
    train_data = load_split(run.data, scene, "train", dynamic=field.dynamic)
    val = load_split(run.data, scene, "val", dynamic=field.dynamic, max_frames=run.train.eval_views)
    summary = train_nerf(field, run.train, train_data, val, layout.out, seed=seed, device=pick_device(),
                         log_dir=layout.logs, resume_dir=layout.resume, code_version=running_code_digest(),
                         lr_param=f"{stage}.train.lr")
    if choice:
        summary.capacity_choice = choice
        write_json(asdict(summary), layout.out / SUMMARY_FILE)
    layout.drop_resume()     # the outputs are written: nothing left to resume
    return summary

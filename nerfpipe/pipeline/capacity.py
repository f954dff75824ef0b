"""Right-sizing as the pipeline runs it ("model no more than a scene needs"): each candidate size trained briefly
and scored on every validation view (``capacity_<group>``), and the choice per scene with the member files that
let ``{model: auto}`` members train it (``capacity_choice``)."""
from __future__ import annotations

import dataclasses
import tempfile
from dataclasses import dataclass
from typing import Mapping

import pandas as pd

from nerfpipe.config.nerf import CapacityConfig, FieldConfig, NeRFTrainConfig
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import read_json, write_json
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation.capacity import candidate_record, choose
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.members import write_member_files
from nerfpipe.pipeline.paths import CHOICE_DIR
from nerfpipe.reporting.capacity import plot_capacity
from nerfpipe.training.trainer import train_nerf


@dataclass(frozen=True)
class CapacityRun:
    field: FieldConfig
    train: NeRFTrainConfig
    data: SceneLoadConfig
    probe: CapacityConfig


def capacity_candidate(group: str, candidate: str, cfg: CapacityRun) -> dict:
    """Train ``candidate`` for ``capacity.steps`` and score it on ``capacity.val_views`` validation views spread
    over the split (0: all; model selection never sees the test views); writes
    ``metrics/capacity/<group>-<candidate>.json``."""
    scene, dynamic = paths.scene_dir(group), cfg.field.dynamic
    train_cfg = dataclasses.replace(cfg.train, steps=cfg.probe.steps, eval_every=cfg.probe.steps,
                                    checkpoint_every=cfg.probe.steps)
    train = load_split(cfg.data, scene, "train", dynamic=dynamic)
    monitor = load_split(cfg.data, scene, "val", dynamic=dynamic, max_frames=train_cfg.eval_views)
    val = load_split(cfg.data, scene, "val", dynamic=dynamic, spread_frames=cfg.probe.val_views or None)
    device = pick_device()
    with tempfile.TemporaryDirectory() as work:     # only the scores are kept
        summary = train_nerf(cfg.field, train_cfg, train, monitor, work, seed=cfg.probe.seed, device=device,
                             progress=False)
        scores, _ = evaluate_run(work, val, device, precision=train_cfg.precision, chunk=train_cfg.chunk)
    record = candidate_record(group, candidate, cfg.field, scores, summary, cfg.probe.steps)
    write_json(record, paths.metrics_file("capacity", f"{group}-{candidate}"))
    print(f"capacity {group}-{candidate}: {scores['psnr']:.2f} dB, {scores['params']} params, "
          f"{summary.train_seconds:.1f} s")
    return record



@dataclass(frozen=True)
class CapacityChoice:
    """What ``capacity_choice`` reads: the tolerance, each group's candidates, and per training stage its members
    and which are ``model: auto``."""
    tolerance_db: float
    candidates: dict[str, tuple[str, ...]]
    auto: Mapping[str, Mapping[str, bool]]


def choose_capacity(cfg: CapacityChoice) -> dict[str, dict]:
    """Per group the candidate with the fewest parameters within the tolerance of the best
    (``runs/capacity/<group>.json``), one member file per training member, the table and the chart."""
    rows = [read_json(paths.metrics_file("capacity", f"{g}-{c}")) for g, names in cfg.candidates.items()
            for c in names]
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
    out = paths.table_file("capacity")
    out.parent.mkdir(parents=True, exist_ok=True)
    table.drop(columns="field_config").to_csv(out, index=False, float_format="%.4f")
    plot_capacity(table, cfg.tolerance_db, paths.figure_dir("capacity") / "capacity.png")
    print(table.drop(columns="field_config").to_string(index=False))
    print("capacity choice: " + ", ".join(f"{g} {p['candidate']}" for g, p in choices.items())
          + (f"; trained by {', '.join(auto)}" if auto else "; no member is `model: auto`"))
    return choices

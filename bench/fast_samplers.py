"""The report's samplers on the feature-plane dynamic members (beyond the report; issue 34, item 4): the default
pipeline in a temporary copy of the repo, through params only, with the dynamic members swapped --
``planes_deform`` (D-NeRF's idea on planes) in D-NeRF's place, ``kplanes`` (T-NeRF's) in T-NeRF's:

- pretraining both (the default's seeds and steps), then the MSE map and the delta mask from ``planes_deform``;
- fine-tuning as the default does: uniform for both, MSE on ``planes_deform`` (report Sec. 5), delta on ``kplanes``
  (Sec. 6), over ``finetune.seeds``;
- the report's sampler claims (and Sec. 4's T- vs D- comparison) judged with the verdict rule of the default report,
  the names swapped (``dnerf`` -> ``planes_deform``, ``tnerf`` -> ``kplanes``).

Not in the default pipeline: the two members' pretraining and fine-tuning add about 13 minutes to its 19 on 2 Zen 5
cores (bf16), over the 30-minute aim. Asserts nothing.

    python -m bench.fast_samplers [--workdir DIR] [--out bench/results/fast_samplers.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import pandas as pd
import yaml

from bench.in_copy import REPO, prepare, repro, set_key
from bench.pipeline_time import machine_record
from nerfpipe.core.files import read_json
from nerfpipe.evaluation.claims import CLAIMS, Chain, Check, Worst, judge
from nerfpipe.evaluation.verdicts import fmt

_PLANES = dict(plane_resolutions=[16, 32, 64], plane_channels=16, time_resolution=25, depth=2, width=64, skips=[],
               tv_weight=1.0e-4, time_smooth_weight=1.0e-3, time_l1_weight=1.0e-4, lr_scale=2.5)
MEMBERS = {"kplanes": {"field": "kplanes", **_PLANES},
           "planes_deform": {"field": "planes_deform", **_PLANES, "deform_plane_resolutions": [16, 32],
                             "deform_depth": 1, "deform_width": 64}}
RENAME = {"dnerf": "planes_deform", "tnerf": "kplanes"}
EDITS = {"pretrain.models": MEMBERS,
         "capacity.dynamic": {"member": "kplanes", "candidates": {"default": {}}},
         "stability.dynamic": ["planes_deform"],
         "weightmaps.mse.model": "planes_deform",
         "weightmaps.delta.model": "planes_deform",
         "weightmaps.delta.colour_model": "kplanes",
         "finetune.uniform.models": ["planes_deform", "kplanes"],
         "finetune.mse.models": ["planes_deform"],
         "finetune.delta.models": ["kplanes"]}
TARGETS = ("eval_pretrain", "eval_finetune")


def renamed(check):
    """A comparison of the default report with its T-NeRF / D-NeRF runs renamed to the planes members."""
    def name(run: str) -> str:
        model, _, sampler = run.partition("-")
        return RENAME.get(model, model) + (f"-{sampler}" if sampler else "")
    if isinstance(check, Check):
        return dataclasses.replace(check, a=name(check.a), b=name(check.b))
    if isinstance(check, Chain):
        return dataclasses.replace(check, names=tuple(name(n) for n in check.names))
    return dataclasses.replace(check, name=name(check.name)) if isinstance(check, Worst) else check


def named(m: dict) -> dict:
    """A metrics file's row, a fine-tuning run named ``<model>-<sampler>`` as the report names it."""
    return {**m, "name": f"{m['model']}-{m['sampler']}"} if "sampler" in m else m


def verdict_rows(metrics: Path, moving_floor_db: float) -> list[dict]:
    runs = {group: pd.DataFrame([named(read_json(p)) for p in sorted((metrics / group).glob("*.json"))])
            for group in ("pretrain", "finetune")}
    rows = []
    for claim in CLAIMS.values():
        for check in (renamed(c) for c in claim.checks if c.group in runs):
            j = judge(check, runs[check.group], moving_floor_db)
            diff = fmt(j.differences[0][1], check.metric) if j.differences else ""
            rows.append({"claim": claim.key, "check": check.label, "a": getattr(check, "a", ""),
                         "b": getattr(check, "b", ""), "metric": check.metric, "verdict": j.verdict,
                         "difference": diff, "note": j.note})
    return rows


def edit_params(params: dict) -> None:
    for key, value in EDITS.items():
        set_key(params, key, value)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", default=None, help="keep the copy here instead of a temporary folder; a copy "
                    "already there is reused (DVC reruns only what changed)")
    ap.add_argument("--out", default=str(REPO / "bench/results/fast_samplers.json"))
    args = ap.parse_args()
    reuse = args.workdir and (Path(args.workdir) / "repo" / "dvc.yaml").is_file()
    work = Path(args.workdir) / "repo" if reuse else prepare(args.workdir, "fast_samplers", edit_params)
    t0 = time.perf_counter()
    repro(work, *TARGETS)
    wall = time.perf_counter() - t0
    params = yaml.safe_load((work / "params.yaml").read_text())
    metrics = work / "metrics"
    runs = {group: [read_json(p) for p in sorted((metrics / group).glob("*.json"))]
            for group in ("pretrain", "finetune", "weightmaps")}
    verdicts = verdict_rows(metrics, params["report"]["moving_floor_db"])
    for v in verdicts:
        print(f"- {v['check']} ({v['a']} vs {v['b']}): **{v['verdict']}** {v['difference']} {v['note']}")
    result = {"machine": machine_record(), "edits": EDITS, "wall_seconds": wall, "reused_copy": bool(reuse),
              "verdicts": verdicts, "runs": runs}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(f"{wall / 60:.1f} min; outputs in {work}; results in {args.out}")


if __name__ == "__main__":
    main()

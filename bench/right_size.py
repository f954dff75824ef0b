"""Right-sizing any member through the pipeline's own capacity stages, in a temporary copy of the repo (params
only): ``capacity.<group>.member`` and its candidates replaced, ``capacity.steps`` set, then ``dvc repro
capacity_choice``; prints each candidate's validation PSNR and parameters and the stage's choice (the fewest
parameters within ``capacity.tolerance_db`` of the best). Asserts nothing.

    python -m bench.right_size --static planes '{p8: {plane_resolutions: [8, 16, 32]}, p16: {}, p32: {...}}' \
        --dynamic kplanes '{k8: {...}, k16: {}}' --add 'pretrain.models.kplanes={field: kplanes, ...}' --steps 2500
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import yaml

from bench.in_copy import prepare, repro
from bench.pipeline_time import machine_record
from bench.time_to_psnr import apply_overrides
from nerfpipe.core.files import read_json


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for group in ("static", "dynamic"):
        ap.add_argument(f"--{group}", nargs=2, metavar=("MEMBER", "CANDIDATES"), default=None,
                        help=f"capacity.{group}.member and its candidates (a YAML mapping)")
    ap.add_argument("--add", action="append", default=[], metavar="KEY=VALUE",
                    help="other params edits, e.g. a new member (as bench.time_to_psnr --set)")
    ap.add_argument("--steps", type=int, default=None, help="capacity.steps")
    ap.add_argument("--workdir", default=None)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    edits: dict = {}

    def edit(params: dict) -> None:
        edits.update(apply_overrides(params, args.add))
        for group in ("static", "dynamic"):
            chosen = getattr(args, group)
            if chosen:
                params["capacity"][group] = {"member": chosen[0], "candidates": yaml.safe_load(chosen[1])}
        if args.steps:
            params["capacity"]["steps"] = args.steps

    work = prepare(args.workdir, "right_size", edit)
    t0 = time.perf_counter()
    repro(work, "capacity_choice")
    wall = time.perf_counter() - t0
    rows = [read_json(p) for p in sorted((work / "metrics" / "capacity").glob("*.json"))]
    choices = {g: work / "runs" / "capacity" / f"{g}.json" for g in ("static", "dynamic")}
    choice = {g: read_json(p) for g, p in choices.items() if p.is_file()}
    for r in rows:
        print({k: r.get(k) for k in ("group", "candidate", "psnr", "ssim", "params", "train_seconds")})
    print(json.dumps(choice, indent=1))
    if args.out:
        capacity = yaml.safe_load((work / "params.yaml").read_text())["capacity"]
        Path(args.out).write_text(json.dumps({"machine": machine_record(), "capacity": capacity, "edits": edits,
                                              "wall_seconds": wall, "rows": rows, "choice": choice}, indent=1) + "\n")
    print(f"{wall / 60:.1f} min; outputs in {work}")


if __name__ == "__main__":
    main()

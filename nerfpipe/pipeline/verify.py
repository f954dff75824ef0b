"""`make verify`: rerun a cheap subset of the default pipeline on this machine, in a throw-away copy of the checkout
(the committed results stay as they are), and say for each quality metric of each rerun stage whether it equals
the committed value (same CPU kind and precision: bitwise), falls within the committed seeds' spread (the 95 %
prediction interval of one more seed: mean +- t(0.975, n - 1) s sqrt(1 + 1/n)), or lies outside it.

    python -m nerfpipe.pipeline.verify [STAGE ...]     # default: DEFAULT_STAGES; exit status 1 if any is outside
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nerfpipe.config.nerf import TRAINING_GROUPS, group_eval
from nerfpipe.core.files import read_json
from nerfpipe.core.params import load_params
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.evaluation.verdicts import t_quantile
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.paths import RunLayout
from nerfpipe.pipeline.workspace import copy_workspace

# one stage per precision path and field kind: the 2D fit, a static NeRF, a time-aware NeRF (about 5 minutes on
# 2 AMX cores, 10 without native bf16)
DEFAULT_STAGES = ("ablate2d@w64-0", "train_static@nerf5d-0", "pretrain@tnerf-0")
SCORED = {"ablate2d": None, "train_static": "static", "pretrain": "dynamic"}     # stage -> training group
QUALITY_KEY = re.compile(r"^(psnr|ssim|msssim|vif|detail)(_|$)")      # quality, not timings or sizes
SEED_SUFFIX = re.compile(r"^(?P<member>.+)-(?P<seed>\d+)$")

IDENTICAL, WITHIN, OUTSIDE, NO_SPREAD = ("identical", "within the seed spread", "OUTSIDE the seed spread",
                                         "no spread (one committed seed)")


def prediction_interval(values) -> tuple[float, float]:
    """Where one more seed's value falls with 95 % probability, from ``values`` of n >= 2 seeds (NaN below that)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size < 2:
        return math.nan, math.nan
    half = t_quantile(v.size) * v.std(ddof=1) * math.sqrt(1 + 1 / v.size)
    return float(v.mean() - half), float(v.mean() + half)


@dataclass(frozen=True)
class Check:
    """One quality metric of one rerun stage against the committed run."""
    file: str
    key: str
    value: float
    committed: float | None          # the committed value of the same seed
    seeds: tuple[float, ...]         # the committed values of every seed of the member

    @property
    def interval(self) -> tuple[float, float]:
        return prediction_interval(self.seeds)

    @property
    def outcome(self) -> str:
        if self.committed is not None and self.value == self.committed:
            return IDENTICAL
        low, high = self.interval
        if not math.isfinite(low):
            return NO_SPREAD
        return WITHIN if low <= self.value <= high else OUTSIDE


def parse_stage(stage: str) -> tuple[str, str, int]:
    """``ablate2d@w64-0`` -> (``ablate2d``, ``w64``, 0); the stages whose runs :func:`score_runs` can score."""
    name, _, item = stage.partition("@")
    m = SEED_SUFFIX.match(item)
    if name not in SCORED or not m:
        raise ValueError(f"cannot verify stage {stage!r}: name a run of {', '.join(SCORED)} as dvc.lock does, "
                         f"e.g. {', '.join(DEFAULT_STAGES)}")
    return name, m["member"], int(m["seed"])


def score_runs(stages: list[str], root: Path) -> dict[str, dict]:
    """The metrics file (repository path) and its content that the pipeline's evaluation would write for each
    stage's run in the checkout ``root``: a 2D fit's own result, a NeRF run scored on its group's test views with
    its evaluation stage's knobs (as eval_static / eval_pretrain score it)."""
    here = Path.cwd()
    os.chdir(root)                               # the pipeline's paths are relative to the checkout
    try:
        params, out = load_params(), {}
        for stage in stages:
            kind, member, seed = parse_stage(stage)
            if kind == "ablate2d":
                layout = RunLayout.of(kind, member, seed)
                out[str(paths.metrics_file(kind, layout.run))] = read_json(layout.out / "result.json")
                continue
            group = SCORED[kind]
            cfg, g = group_eval(params, group), TRAINING_GROUPS[group]
            test = load_split(cfg.data, paths.scene_dir(group), "test", dynamic=group == "dynamic",
                              spread_frames=cfg.eval.max_views or None)
            layout = RunLayout.of(g.stage, member, seed)
            res, _ = evaluate_run(layout.out, test, pick_device(), precision=cfg.eval.precision,
                                  chunk=cfg.eval.chunk, perceptual=cfg.eval.perceptual, crop=cfg.eval.crop)
            out[str(paths.metrics_file(g.metrics, layout.run))] = res
        return out
    finally:
        os.chdir(here)


def compare(rerun: dict[str, dict], committed_root: Path) -> list[Check]:
    """Every quality metric of the rerun metrics (repository path of the metrics file -> its content) against the
    committed files of the same member (every ``<member>-<seed>.json`` beside it) under ``committed_root``."""
    checks = []
    for rel, new in rerun.items():
        path = Path(rel)
        member = SEED_SUFFIX.match(path.stem)["member"]          # every verified run is <member>-<seed>
        same_member = [f for f in (committed_root / path.parent).glob(f"{member}-*.json")
                       if (m := SEED_SUFFIX.match(f.stem)) and m["member"] == member]
        seeds = {f.stem: json.loads(f.read_text()) for f in sorted(same_member)}
        same = seeds.get(path.stem, {})
        for key, value in new.items():
            if not (QUALITY_KEY.match(key) and _number(value)):
                continue
            others = tuple(float(s[key]) for s in seeds.values() if _number(s.get(key)))
            checks.append(Check(rel, key, float(value), float(same[key]) if _number(same.get(key)) else None, others))
    return checks


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def run_stages(repo: Path, stages: list[str], work: Path) -> Path:
    """``dvc repro`` of ``stages`` (and what they need) in a fresh copy of ``repo`` under ``work``."""
    copy = copy_workspace(repo, work / "checkout")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}   # the copy imports its own nerfpipe
    env.update(DVC_NO_ANALYTICS="1", PYTHONUNBUFFERED="1",
               PATH=f"{Path(sys.executable).parent}:{env.get('PATH', '')}")
    subprocess.run([sys.executable, "-m", "stages.check_params"], cwd=copy, env=env, check=True)
    subprocess.run([sys.executable, "-m", "dvc", "repro", *stages], cwd=copy, env=env, check=True)
    return copy


def report(checks: list[Check], committed_precision: dict[str, str], rerun_precision: dict[str, str]) -> str:
    lines = ["| metrics file | key | this machine | committed (same seed) | committed seeds' 95 % range | outcome |",
             "|---|---|---|---|---|---|"]
    for c in checks:
        low, high = c.interval
        rng = f"{low:.4f} .. {high:.4f}" if math.isfinite(low) else "n/a"
        same = f"{c.committed:.4f}" if c.committed is not None else "n/a"
        lines.append(f"| {c.file} | {c.key} | {c.value:.4f} | {same} | {rng} | {c.outcome} |")
    for f in dict.fromkeys(c.file for c in checks):
        lines.append(f"\n{f}: committed precision {committed_precision.get(f, 'n/a')}, "
                     f"this machine's {rerun_precision.get(f, 'n/a')}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("stages", nargs="*", default=list(DEFAULT_STAGES),
                    help="runs of ablate2d, train_static or pretrain, as dvc.lock names them")
    ap.add_argument("--repo", type=Path, default=Path.cwd(), help="the checkout with the committed results")
    args = ap.parse_args(argv)
    for stage in args.stages:                    # a bad name is an error before any training
        parse_stage(stage)
    with tempfile.TemporaryDirectory(prefix="nerfpipe_verify_") as tmp:
        copy = run_stages(args.repo, args.stages, Path(tmp))
        rerun = score_runs(args.stages, copy)
    checks = compare(rerun, args.repo)
    committed = {f: json.loads((args.repo / f).read_text()).get("precision", "n/a") if (args.repo / f).exists()
                 else "n/a" for f in rerun}
    print(report(checks, committed, {f: r.get("precision", "n/a") for f, r in rerun.items()}))
    print(f"\n{len(checks)} metrics: " + ", ".join(f"{sum(c.outcome == o for c in checks)} {o}"
                                                   for o in (IDENTICAL, WITHIN, OUTSIDE, NO_SPREAD)))
    return 1 if any(c.outcome == OUTSIDE for c in checks) or not checks else 0


if __name__ == "__main__":
    sys.exit(main())

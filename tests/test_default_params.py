"""The committed params.yaml end to end, every stage of dvc.yaml once, with few steps: the knobs that decide shapes
(image sizes, samples per ray, crops), metrics (the perceptual set) and precision stay the defaults, so a default
`dvc repro` cannot fail on a combination that the tiny-params pipeline never builds. Only counts shrink: steps,
training frames, seeds and members."""
from __future__ import annotations

import copy
import importlib
import json
import math
import shlex
import time

import pytest
import torch
import yaml

from nerfpipe.config.pipeline import check_all
from nerfpipe.core.runtime import resolve_precision
from nerfpipe.pipeline.cli import stage_main
from tests.conftest import REPO
from tests.dvc_checks import stage_records
from tests.pipeline_utils import copy_repo

pytestmark = pytest.mark.slow

STEPS = 4
PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


def few_steps(defaults: dict) -> dict:
    """The default params with counts shrunk to seconds; every shape, metric and precision key as committed."""
    p = copy.deepcopy(defaults)
    for key in ("static", "dynamic"):          # frame counts: the renders keep their size and samples per ray
        p["data"][key].update(n_train=4, n_val=2, n_test=2)
    for stage in ("eval_static", "eval_pretrain"):
        p[stage]["gif_frames"] = 2                # the GIFs keep their size
    p["ablate2d"]["seeds"] = [0]
    p["ablate2d"]["train"]["epochs"] = 1
    p["ablate2d"]["configs"] = {k: p["ablate2d"]["configs"][k] for k in ("w64", "nope")}
    for group in ("train_static", "pretrain"):
        p[group]["seeds"] = [0]
        p[group]["train"].update(steps=STEPS, eval_every=2, checkpoint_every=2)
    p["train_static"]["variants"] = {"nerf5d": p["train_static"]["variants"]["nerf5d"]}
    p["stability"]["static"] = ["nerf5d"]
    p["finetune"].update(seeds=[0], start_seeds=[0], eval_at=[1.5, 2.0])
    delta = p["weightmaps"]["delta"]             # the mask the sampler uses and the report's, not all nine scored
    delta["variants"] = list(dict.fromkeys(["report", "colour", delta["mask"]]))
    p["stability"]["steps"] = p["capacity"]["steps"] = STEPS
    return p


def run_stage(cmd: str) -> None:
    """``python -m stages.<name> ARGS`` in this process (one torch import for the whole pipeline)."""
    argv = shlex.split(cmd)
    assert argv[:2] == ["python", "-m"] and argv[2].startswith("stages."), cmd
    module = importlib.import_module(argv[2])
    stage_main(module.parser, module.configure, module.run, argv[3:])


def test_every_stage_runs_on_the_default_params_with_few_steps(tmp_path, monkeypatch):
    repo = copy_repo(tmp_path / "repo")
    params = few_steps(PARAMS)
    check_all(params)
    defaults = PARAMS
    assert params["data"]["static"]["resolution"] == defaults["data"]["static"]["resolution"]
    assert params["eval_finetune"] == defaults["eval_finetune"]
    assert {k: v for k, v in params["eval_static"].items() if k != "gif_frames"} == {
        k: v for k, v in defaults["eval_static"].items() if k != "gif_frames"}
    (repo / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    stages = stage_records(repo)                     # dvc.yaml's order: every stage after those it reads
    monkeypatch.chdir(repo)
    monkeypatch.syspath_prepend(str(repo))
    for stage in stages:
        t0 = time.perf_counter()
        run_stage(stage["cmd"])
        print(f"SMOKE {stage['name']}: {time.perf_counter() - t0:.1f} s")

    names = {s["name"] for s in stages}
    assert {"train_static@nerf5d-0", "pretrain@dnerf-0", "weightmap_delta@0", "finetune_delta@tnerf-0-0",
            "eval_finetune", "stability_dynamic@dnerf-1", "capacity_choice", "report"} <= names, names
    precision = resolve_precision("auto", torch.device("cpu"))
    wanted = {f"{m}{part}" for m in defaults["eval_pretrain"]["perceptual"] for part in ("", "_moving")}
    for group in ("static", "pretrain"):
        for path in sorted((repo / "metrics" / group).glob("*.json")):
            m = json.loads(path.read_text())
            assert m["precision"] == precision and m["steps"] == STEPS, path
            assert m["views"] == params["data"]["static" if group == "static" else "dynamic"]["n_test"], path
            shown = {k for k in wanted if k in m and math.isfinite(m[k])}
            assert shown >= {k for k in wanted if group == "pretrain" or not k.endswith("_moving")}, (path, shown)
    finetune = json.loads((repo / "metrics/finetune/tnerf-delta-from0-0.json").read_text())
    assert finetune["precision"] == precision and set(finetune["steps"]) == {"6", "8"}
    assert all(math.isfinite(finetune[f"{m}_moving"]) for m in defaults["eval_finetune"]["perceptual"])
    delta = json.loads((repo / "metrics/weightmaps/delta-0.json").read_text())
    assert delta["mask"] == defaults["weightmaps"]["delta"]["mask"]
    report = (repo / "reports/report.md").read_text()
    assert "Table 1" in report and f"{precision}" in report

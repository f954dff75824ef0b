"""End to end, the whole pipeline on tiny params through the repo's own dvc.yaml in a git repo (the shared tiny
run, one seed, then a second seed for the dynamic stages: only that seed's stages run):

- pretrain -> weight maps -> fine-tuning with each pixel sampler -> the comparison table; then the user's workflow:
  edit a sampler knob, `dvc status` names only that sampler's runs, `dvc repro`, `dvc metrics diff` shows only theirs;
- every other stage and the report: every figure it links exists and decodes, its numbers are the files' numbers,
  the report's own Table 1 appears in both conventions, and a report knob reruns only the report;
- the cache: `dvc status` is clean, a second `dvc repro` runs nothing, and a deleted training output comes back
  with `dvc checkout` without a training log line written.
"""
import json
import re
import shutil
import time

import imageio.v3 as iio
import numpy as np
import pandas as pd
import pytest
import yaml

from nerfpipe.evaluation.reference import TABLE1
from tests.pipeline_utils import copy_run, dvc, edit_params, git_commit, ran_stages, stale_stages

pytestmark = pytest.mark.slow


def test_finetune_chain_and_sampler_knob_workflow(tmp_path, tiny_run):
    assert {"weightmap_mse@0", "weightmap_delta@0", "finetune_uniform@dnerf-0-0", "finetune_mse@dnerf-0-0",
            "finetune_delta@tnerf-0-0", "eval_finetune"} <= set(ran_stages(tiny_run.stdout))
    repo = copy_run(tiny_run, tmp_path / "repo")
    # the sampler comparison needs 2 runs (the other stages keep one seed): a second pretrained start trains its
    # pretraining, its own weight maps and its own fine-tuning runs, and nothing of the first start
    edit_params(repo, lambda p: (p["pretrain"].update(seeds=[0, 1]), p["finetune"].update(start_seeds=[0, 1])))
    first = dvc(repo, "repro", "eval_finetune")
    stages = set(ran_stages(first.stdout))
    assert stages == {"pretrain@tnerf-1", "pretrain@dnerf-1", "weightmap_mse@1", "weightmap_delta@1",
                      "finetune_uniform@tnerf-1-0", "finetune_uniform@dnerf-1-0", "finetune_mse@dnerf-1-0",
                      "finetune_delta@tnerf-1-0", "eval_finetune"}, stages

    name = lambda m, s, start: f"metrics/finetune/{m}-{s}-from{start}-0.json"
    runs = {(m, s, start) for m, s in (("dnerf", "uniform"), ("tnerf", "uniform"), ("dnerf", "mse"), ("tnerf", "delta"))
            for start in (0, 1)}
    for model, sampler, start in runs:
        m = json.loads((repo / name(model, sampler, start)).read_text())
        assert m["start_step"] == 6 and m["step"] == 12 and set(m["steps"]) == {"9", "12"}
        assert m["start_seed"] == start and m["seed"] == 0
        for step in m["steps"].values():
            assert {"psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static", "train_seconds",
                    "sampler_seconds"} <= set(step)
        assert m["psnr"] == m["steps"]["12"]["psnr"]
    # each start continues its own pretrained model: the same sampler and seed from the two starts differ
    load = lambda m, s, start: json.loads((repo / name(m, s, start)).read_text())["steps"]["12"]
    assert load("dnerf", "uniform", 0)["psnr"] != load("dnerf", "uniform", 1)["psnr"]
    # the table: mean and sample std over the two runs, and each guided run minus its uniform twin (same start, seed)
    table = pd.read_csv(repo / "reports/tables/finetune.csv")
    assert len(table) == 4 * 2 and (table["seeds"] == 2).all() and (table["starts"] == 2).all()
    row = table[(table["model"] == "dnerf") & (table["sampler"] == "mse") & (table["step"] == 12)].iloc[0]
    a, b = load("dnerf", "mse", 0)["psnr"], load("dnerf", "mse", 1)["psnr"]
    assert row["psnr"] == pytest.approx((a + b) / 2, abs=1e-4)
    assert row["psnr_std"] == pytest.approx(abs(a - b) / 2 ** 0.5, abs=1e-4)
    diffs = [load("dnerf", "mse", s)["psnr"] - load("dnerf", "uniform", s)["psnr"] for s in (0, 1)]
    assert row["psnr_vs_uniform"] == pytest.approx(np.mean(diffs), abs=1e-4)
    # the delta mask is scored against the ground-truth motion masks of the procedural scene
    delta = json.loads((repo / "metrics/weightmaps/delta-0.json").read_text())
    assert {"iou", "precision", "recall", "threshold", "mask_fraction"} <= set(delta)
    # the map runs at the precision its params name (tiny: fp32), not at a fixed bf16
    assert json.loads((repo / "runs/weightmaps/delta-0/info.json").read_text())["map_precision"] == "fp32"
    for fig in ("weightmaps/mse-0.png", "weightmaps/delta-0.png", "finetune/curves.png", "finetune/dnerf_frames.png",
                "finetune/tnerf_crops.png"):
        img = iio.imread(repo / "reports/figures" / fig)
        assert img.ndim == 3 and min(img.shape[:2]) > 150 and img[..., :3].std() > 5, fig

    # an evaluation edit retrains no fine-tuning run: the stages keep their models at every evaluation step
    split = yaml.safe_load((repo / "params.yaml").read_text())["data"]["dynamic"]["test_split"]
    edit_params(repo, lambda p: p["data"]["dynamic"].update(test_split="val" if split == "test" else "test"))
    stale = stale_stages(repo, "eval_finetune")
    assert "eval_finetune" in stale and not [s for s in stale if s.startswith("finetune_")], stale
    edit_params(repo, lambda p: p["data"]["dynamic"].update(test_split=split))
    edit_params(repo, lambda p: p["eval_finetune"].update(max_views=1))
    assert stale_stages(repo, "eval_finetune") == {"eval_finetune"}
    assert ran_stages(dvc(repo, "repro", "eval_finetune").stdout) == ["eval_finetune"]
    one = json.loads((repo / "metrics/finetune/dnerf-mse-from0-0.json").read_text())
    assert one["views"] == 1 and set(one["steps"]) == {"9", "12"}

    git_commit(repo, "two starts")
    # a weight map rerun that comes out the same (only its info.json timings change) retrains no fine-tuning run:
    # they read its arrays; eval_finetune reads the timings
    dvc(repo, "repro", "--force", "--single-item", "weightmap_mse@0")
    assert stale_stages(repo, "eval_finetune") == {"eval_finetune"}
    assert ran_stages(dvc(repo, "repro", "eval_finetune").stdout) == ["eval_finetune"]
    edit_params(repo, lambda p: p["weightmaps"]["mse"].update(exponent=1.0))
    mse_stages = {"weightmap_mse@0", "weightmap_mse@1", "finetune_mse@dnerf-0-0", "finetune_mse@dnerf-1-0"}
    assert stale_stages(repo, "eval_finetune") == mse_stages      # what reads the knob (the rest follows their outputs)
    rerun = dvc(repo, "repro", "eval_finetune")
    assert set(ran_stages(rerun.stdout)) == mse_stages | {"eval_finetune"}
    diff = json.loads(dvc(repo, "metrics", "diff", "--json").stdout)
    changed = {path for path, values in diff.items() if values}
    assert changed == {f"metrics/finetune/dnerf-mse-from{start}-0.json" for start in (0, 1)}, changed


    edit_params(repo, lambda p: p["finetune"]["delta"].update(mix=0.8))
    assert stale_stages(repo, "eval_finetune") == {"finetune_delta@tnerf-0-0", "finetune_delta@tnerf-1-0"}

    # ------------------------------------------------------------------ the rest of the pipeline and the report
    everything = dvc(repo, "repro")
    ran = set(ran_stages(everything.stdout))
    assert "report" in ran and not {s for s in ran if s.startswith(("ablate2d@", "train_static@"))}, ran
    assert dvc(repo, "status", "--json").stdout.strip() in ("{}", "")
    report = (repo / "reports/report.md").read_text()
    for link in re.findall(r"\]\((figures/[^)]+)\)", report):
        path = repo / "reports" / link
        assert path.is_file(), link
        img = iio.imread(path, index=0 if path.suffix == ".gif" else None)
        assert img.ndim == 3 and min(img.shape[:2]) >= 16 and img[..., :3].std() > 1, link
    # the numbers of the report's tables are the files' numbers
    static = pd.read_csv(repo / "reports/tables/static.csv")
    for row in static.to_dict("records"):
        runs = [json.loads((repo / f"metrics/static/{row['name']}-0.json").read_text())]
        assert row["psnr"] == pytest.approx(runs[0]["psnr"], abs=1e-4)
        assert f"| {row['name']} | 1 | {row['psnr']:.2f} |" in report                       # quality table
        assert f"| {row['name']} | {row['field']} | {row['point_sampler']} |" in report     # its cost table
    # beyond the report: the feature-plane member against the 5D NeRF, paired by seed
    verdict = r"\*\*(holds|within noise|does not hold|not measured)\*\*"
    assert re.search(r"- `planes` beats the 5D NeRF in PSNR: " + verdict, report)
    l4 = TABLE1["l4"]
    # the seed's l4 in standard PSNR beside ours, its peak-255 value in the last column
    assert "| 31.57 |" in report and "| 79.70 |" in report and f"{l4.psnr_report:.2f} | {l4.psnr:.2f}" == "79.70 | 31.57"
    # a presentation knob reruns the report only
    edit_params(repo, lambda p: p["report"].update(dpi=80))
    only = dvc(repo, "repro")
    assert ran_stages(only.stdout) == ["report"], only.stdout

    # ------------------------------------------------------------------ the cache restores, nothing retrains
    t0 = time.perf_counter()
    again = dvc(repo, "repro")
    print(f"a second dvc repro of the whole tiny pipeline: {time.perf_counter() - t0:.1f} s")
    assert ran_stages(again.stdout) == []
    logs = repo / "logs/train_static/nerf3d-0"
    before = {p: p.read_bytes() for p in logs.rglob("*") if p.is_file()}
    model = repo / "runs/train_static/nerf3d-0/model.pt"
    content = model.read_bytes()
    shutil.rmtree(repo / "runs/train_static/nerf3d-0")
    shutil.rmtree(logs)
    dvc(repo, "checkout")
    assert model.read_bytes() == content
    third = dvc(repo, "repro")
    assert ran_stages(third.stdout) == []
    assert {p: p.read_bytes() for p in logs.rglob("*") if p.is_file()} == before       # no training log line


@pytest.mark.parametrize("run", ["dnerf-mse-from0-0", "tnerf-delta-from0-0"])
def test_a_finetuning_metrics_file_is_its_saved_models_scores(tiny_run, run):
    """What `dvc metrics diff` compares for the samplers (metrics/finetune/) re-scored from the run's saved model:
    the last evaluation step's scores are those of runs/finetune/<run>/model.pt on the test frames, and the model
    the run kept at that step is the same model."""
    import torch

    from nerfpipe.config.finetune import EvalFinetuneConfig
    from nerfpipe.config.scenes import SceneLoadConfig
    from nerfpipe.core.params import load_params, load_section
    from nerfpipe.data.from_config import load_split
    from nerfpipe.data.models import load_model, snapshot_file
    from nerfpipe.evaluation.scoring import view_metrics
    from nerfpipe.nerf.model import render_views
    from tests.resume_utils import model_tensors

    repo = tiny_run.repo
    params = load_params(repo / "params.yaml")
    data = load_section(SceneLoadConfig, "data.dynamic", params, keys=("resolution", "white_background", "test_split"))
    ev = load_section(EvalFinetuneConfig, "eval_finetune", params)
    test = load_split(data, repo / "data/scenes/dynamic", "test", dynamic=True)
    record = json.loads((repo / "metrics/finetune" / f"{run}.json").read_text())
    last = max(record["steps"], key=int)
    model, info = load_model(repo / "runs/finetune" / run, torch.device("cpu"))
    assert info["step"] == int(last) == record["step"]
    kept, kept_info = load_model(snapshot_file(repo / "runs/finetune" / run, int(last)), torch.device("cpu"))
    assert kept_info["step"] == info["step"]
    assert all(torch.equal(a, b) for a, b in zip(model_tensors(model.state_dict()), model_tensors(kept.state_dict())))
    shown = list(range(len(test) if ev.max_views == 0 else min(ev.max_views, len(test))))
    views = render_views(model, test, torch.device("cpu"), precision=ev.precision, chunk=ev.chunk, indices=shown)
    again = view_metrics(views["rgb"], test.images[shown], None if test.masks is None else test.masks[shown])
    for key in ("psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving"):
        assert again[key] == pytest.approx(record["steps"][last][key], abs=1e-6), key
        assert again[key] == pytest.approx(record[key], abs=1e-6), key

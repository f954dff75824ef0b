"""End to end: scenes -> static NeRF variants -> dynamic pretrain -> evaluation, with tiny params through the repo's
own dvc.yaml (each test starts from the shared tiny run): a killed training stage resumes under `dvc repro` (not
after a code change), the metrics are what the saved models score, editing one knob reruns only its dependents, and
a scene rerun changes nothing downstream."""
import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
import torch

from nerfpipe.reporting.overview import collect_runs
from tests.pipeline_utils import copy_run, dvc, edit_params, lock_hash, ran_stages, stale_stages

pytestmark = pytest.mark.slow
CPU = torch.device("cpu")


def _independent_scores(repo, run_dir, scene_dir, test_split, dynamic):
    """PSNR of a saved model on the test views, from the loader, the model file and a numpy formula only."""
    from nerfpipe.data.loader import load_scene
    from nerfpipe.data.models import load_model
    from nerfpipe.nerf.model import render_views
    test = load_scene(repo / scene_dir, "test", resolution=16, test_split=test_split, require_time=dynamic)
    model, _ = load_model(repo / run_dir, CPU)
    rgb = render_views(model, test, CPU, precision="fp32", chunk=1024)["rgb"]
    mse = ((rgb.astype(np.float64) - test.images) ** 2).mean(axis=(1, 2, 3))
    return float(np.mean(-10 * np.log10(mse)))


def test_nerf_pipeline_resume_granular_params_and_cache(tmp_path, tiny_run):
    assert {"train_static@nerf5d-0", "train_static@nerf3d-0", "train_static@nerf5d_nope-0", "eval_static",
            "pretrain@tnerf-0", "pretrain@dnerf-0", "eval_pretrain"} <= set(ran_stages(tiny_run.stdout))
    repo = copy_run(tiny_run, tmp_path / "repo")
    # a new value of one member's knob: that member trains anew (nothing cached has it) and is killed midway
    edit_params(repo, lambda p: p["train_static"]["variants"]["nerf5d_nope"].update(n_fine=6))
    dvc(repo, "repro", "capacity_choice")          # upstream, uninterrupted: the stop below is for the training stage
    killed = dvc(repo, "repro", "train_static@nerf5d_nope-0", check=False, env={"NERFPIPE_STOP_AFTER_STEP": "4"})
    assert killed.returncode != 0
    assert "stopped after the checkpoint of step 4" in killed.stdout + killed.stderr

    full = dvc(repo, "repro", "eval_static", "eval_pretrain")
    assert "resuming from checkpoints/train_static/nerf5d_nope-0/checkpoint.pt at step 4" in full.stdout
    assert set(ran_stages(full.stdout)) == {"train_static@nerf5d_nope-0", "eval_static"}      # the rest is cached
    assert not (repo / "checkpoints").exists()          # resume scratch is dropped once a run has its outputs
    for name in ("nerf5d", "nerf3d", "nerf5d_nope"):
        m = json.loads((repo / f"metrics/static/{name}-0.json").read_text())
        assert m["steps"] == 6 and m["views"] == 2 and m["seed"] == 0
        assert m["psnr"] == pytest.approx(_independent_scores(repo, f"runs/train_static/{name}-0",
                                                              "data/scenes/static", "test", False), abs=1e-4)
        assert m["point_sampler"] == ("occupancy" if name == "nerf3d" else "hierarchical")
    for name in ("tnerf", "dnerf"):
        m = json.loads((repo / f"metrics/pretrain/{name}-0.json").read_text())
        assert {"psnr_moving", "psnr_static", "ssim_moving", "ssim_static"} <= set(m)
        assert m["psnr"] == pytest.approx(_independent_scores(repo, f"runs/pretrain/{name}-0",
                                                              "data/scenes/dynamic", "test", True), abs=1e-4)
    for group, gifs in (("static", {"turntable.gif": 2}), ("pretrain", {"tnerf_time.gif": 2, "dnerf_time.gif": 2})):
        for fig in ("curves.png", "views.png", "speed_accuracy.png"):
            img = iio.imread(repo / "reports/figures" / group / fig)
            assert img.ndim == 3 and min(img.shape[:2]) > 200 and img[..., :3].std() > 10, (group, fig)
        for gif, frames in gifs.items():
            movie = iio.imread(repo / "reports/figures" / group / gif, index=None)
            assert movie.shape[:3] == (frames, 16, 16), (group, gif)
    assert "psnr_moving" in (repo / "reports/tables/pretrain.csv").read_text().splitlines()[0]

    # the test split is read by the evaluation only: editing it retrains nothing
    scene_hash = lock_hash(repo, "make_scene@dynamic", "data/scenes/dynamic")
    edit_params(repo, lambda p: p["data"]["dynamic"].update(test_split="val"))
    assert stale_stages(repo, "eval_static", "eval_pretrain") == {"make_scene@dynamic", "eval_pretrain"}
    rerun = dvc(repo, "repro", "eval_static", "eval_pretrain")
    assert set(ran_stages(rerun.stdout)) == {"make_scene@dynamic", "eval_pretrain"}
    assert lock_hash(repo, "make_scene@dynamic", "data/scenes/dynamic") == scene_hash
    # a forced rerun of a scene stage writes the same bytes: nothing downstream becomes stale
    dvc(repo, "repro", "-f", "-s", "make_scene@static")
    assert stale_stages(repo, "eval_static") == set()

    # capacity_choice reads which members are `model: auto`: it reruns (seconds), its member files do not change
    edit_params(repo, lambda p: p["train_static"]["variants"]["nerf3d"].update(width=12))
    assert stale_stages(repo, "eval_static", "eval_pretrain") == {"train_static@nerf3d-0", "eval_static",
                                                                   "capacity_choice"}
    edit_params(repo, lambda p: p["pretrain"]["models"]["dnerf"].update(deform_width=12))
    assert stale_stages(repo, "eval_static", "eval_pretrain") == {
        "train_static@nerf3d-0", "eval_static", "pretrain@dnerf-0", "eval_pretrain", "capacity_choice"}


def test_model_auto_trains_the_capacity_choice_and_only_it_reruns(tmp_path, tiny_run):
    repo = copy_run(tiny_run, tmp_path / "repo")
    table = (repo / "reports/tables/capacity.csv").read_text().splitlines()
    assert table[0].startswith("group,candidate") and len(table) == 1 + 4      # 2 candidates x 2 scenes
    marker = (repo / "runs/capacity/members/train_static/nerf3d.json").read_bytes()
    assert json.loads(marker) == {"stage": "train_static", "member": "nerf3d", "auto": False}

    edit_params(repo, lambda p: p["train_static"]["variants"].update(auto={"model": "auto"}))
    out = dvc(repo, "repro", "eval_static").stdout
    assert set(ran_stages(out)) == {"capacity_choice", "train_static@auto-0", "eval_static"}
    choice = json.loads((repo / "runs/capacity/static.json").read_text())
    summary = json.loads((repo / "runs/train_static/auto-0/summary.json").read_text())
    assert summary["capacity_choice"] == choice["choice"] in ("narrow", "default")
    saved = torch.load(repo / "runs/train_static/auto-0/model.pt", map_location="cpu", weights_only=False)
    assert saved["field_config"]["width"] == (8 if choice["choice"] == "narrow" else 16)
    assert json.loads((repo / "metrics/static/auto-0.json").read_text())["capacity_choice"] == choice["choice"]
    assert (repo / "runs/capacity/members/train_static/nerf3d.json").read_bytes() == marker

    # a new tolerance reruns the choice; of the training runs at most the auto member follows
    edit_params(repo, lambda p: p["capacity"].update(tolerance_db=0.0))
    assert stale_stages(repo, "eval_static") == {"capacity_choice"}
    out = dvc(repo, "repro", "eval_static").stdout
    assert set(ran_stages(out)) <= {"capacity_choice", "train_static@auto-0", "eval_static"}
    best = json.loads((repo / "runs/capacity/static.json").read_text())
    assert best["choice"] == best["best"]


def test_a_code_change_retrains_from_step_zero(tmp_path, tiny_run):
    repo = copy_run(tiny_run, tmp_path / "repo")
    edit_params(repo, lambda p: p["pretrain"]["models"]["tnerf"].update(time_freqs=3))    # nothing cached has it
    dvc(repo, "repro", "capacity_choice")
    killed = dvc(repo, "repro", "pretrain@tnerf-0", check=False, env={"NERFPIPE_STOP_AFTER_STEP": "4"})
    assert "stopped after the checkpoint of step 4" in killed.stdout + killed.stderr
    assert (repo / "checkpoints/pretrain/tnerf-0/checkpoint.pt").is_file()
    volume = repo / "nerfpipe/nerf/render/volume.py"                 # a file in the stage's import closure
    volume.write_text(volume.read_text() + "\n# an edit: the checkpoint was written by other code\n")
    again = dvc(repo, "repro", "pretrain@tnerf-0")
    assert "resuming" not in again.stdout
    assert "belongs to other params, data or code; starting from scratch" in again.stdout
    summary = json.loads((repo / "runs/pretrain/tnerf-0/summary.json").read_text())
    assert summary["resumed_from"] == 0 and summary["steps"] == 6


def test_members_removed_added_and_renamed_run_end_to_end_and_write_only_theirs(tmp_path, tiny_run):
    repo = copy_run(tiny_run, tmp_path / "repo")          # every default member has run and is committed

    def fewer_members(p):
        p["train_static"]["variants"] = {"n3": {"field": "nerf3d"}}          # the others removed, one renamed
        # tnerf removed, a new name added
        p["pretrain"]["models"] = {"dnerf": p["pretrain"]["models"]["dnerf"], "t2": {"field": "tnerf", "time_freqs": 4}}
        p["capacity"]["static"]["member"], p["capacity"]["dynamic"]["member"] = "n3", "t2"
        p["weightmaps"]["delta"]["colour_model"] = "t2"                       # a rename follows its references
        p["stability"].update(static=["n3"], dynamic=["dnerf"])
        p["finetune"]["uniform"]["models"] = ["dnerf", "t2"]
        p["finetune"]["delta"]["models"] = ["dnerf"]                          # tnerf-delta removed, dnerf-delta added
    edit_params(repo, fewer_members)
    dvc(repo, "repro", "eval_static", "eval_pretrain", "eval_finetune")
    assert sorted(f.name for f in (repo / "metrics/static").glob("*.json")) == ["n3-0.json"]
    assert sorted(f.name for f in (repo / "metrics/pretrain").glob("*.json")) == ["dnerf-0.json", "t2-0.json"]
    finetune = ["dnerf-delta-from0-0.json", "dnerf-mse-from0-0.json", "dnerf-uniform-from0-0.json", "t2-uniform-from0-0.json"]
    assert sorted(f.name for f in (repo / "metrics/finetune").glob("*.json")) == finetune
    shown = json.loads(dvc(repo, "metrics", "show", "--json").stdout)
    files = {path for rev in shown.values() for path in rev.get("data", {})}
    assert sorted(Path(f).name for f in files if f.startswith("metrics/finetune/")) == finetune
    # metrics/finetune is eval_finetune's output alone: DVC empties it before the stage runs, so the removed run's
    # file is gone with it (the removed stage's own outputs, runs/finetune/tnerf-delta-from0-0, stay)
    assert not (repo / "metrics/finetune/tnerf-delta-from0-0.json").exists()
    assert (repo / "runs/finetune/tnerf-delta-from0-0").is_dir()
    runs = collect_runs(repo / "metrics")
    assert set(runs[runs["group"] == "dynamic fine-tune"]["method"]) == {"dnerf-delta", "dnerf-mse", "dnerf-uniform",
                                                                         "t2-uniform"}
    assert set(runs[runs["group"] == "static NeRF"]["method"]) == {"n3"}
    assert (repo / "reports/tables/static.csv").read_text().splitlines()[1].startswith("n3,")
    assert dvc(repo, "status", "eval_static", "eval_pretrain", "eval_finetune", "--json").stdout.strip() in ("{}", "")

"""End to end: scenes -> static NeRF variants -> dynamic pretrain -> evaluation, with tiny params through the repo's
own dvc.yaml; a killed training stage resumes under `dvc repro`; editing one variant reruns only its dependents."""
import json

import pytest

from tests.pipeline_utils import copy_repo, dvc, edit_params, ran_stages

pytestmark = pytest.mark.slow

TINY_TRAIN = dict(steps=6, batch_rays=64, precision="fp32", eval_every=3, eval_views=1, checkpoint_every=2,
                  log_every=2, chunk=1024)
TINY_FIELD = dict(depth=2, width=16, skips=[], n_coarse=8, n_fine=8)
TINY_OCCUPANCY = dict(depth=2, width=16, skips=[], n_coarse=16, n_fine=0, sampler="occupancy", grid_resolution=8)
TINY_EVAL = dict(chunk=1024, max_views=0, gif_frames=2, gif_resolution=16)


def _tiny(p):
    for key in ("static", "dynamic"):
        p["data"][key].update(resolution=16, n_train=12, n_val=2, n_test=2, supersample=1)
    p["train_static"]["train"].update(TINY_TRAIN)
    p["train_static"]["variants"] = {
        "nerf5d": {"field": "nerf5d", **TINY_FIELD, "fine_network": True},
        "nerf3d": {"field": "nerf3d", **TINY_OCCUPANCY},
        "nerf5d_nope": {"field": "nerf5d_nope", **TINY_FIELD},
    }
    p["pretrain"]["train"].update(TINY_TRAIN, grid_update_every=2)
    p["pretrain"]["models"] = {
        "tnerf": {"field": "tnerf", **TINY_FIELD},
        "dnerf": {"field": "dnerf", **TINY_OCCUPANCY, "deform_depth": 2, "deform_width": 16},
    }
    p["eval_static"].update(TINY_EVAL)
    p["eval_pretrain"].update(TINY_EVAL)


def test_nerf_pipeline_resume_and_granular_params(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    edit_params(repo, _tiny)

    killed = dvc(repo, "repro", "train_static@nerf5d", check=False, env={"NERFPIPE_STOP_AFTER_STEP": "4"})
    assert killed.returncode != 0
    assert "stopped after the checkpoint of step 4" in killed.stdout + killed.stderr

    full = dvc(repo, "repro", "eval_static", "eval_pretrain")
    assert "resuming from runs/static/nerf5d/checkpoint.pt at step 4" in full.stdout
    assert set(ran_stages(full.stdout)) >= {"make_dynamic_scene", "train_static@nerf5d",
                                            "train_static@nerf3d", "train_static@nerf5d_nope", "eval_static",
                                            "pretrain@tnerf", "pretrain@dnerf", "eval_pretrain"}
    for name in ("nerf5d", "nerf3d", "nerf5d_nope"):
        m = json.loads((repo / f"metrics/static/{name}.json").read_text())
        assert 0 < m["psnr"] < 60 and m["steps"] == 6 and m["views"] == 2
        assert m["sampler"] == ("occupancy" if name == "nerf3d" else "hierarchical")
    for name in ("tnerf", "dnerf"):
        m = json.loads((repo / f"metrics/pretrain/{name}.json").read_text())
        assert {"psnr_moving", "psnr_static", "ssim_moving", "ssim_static"} <= set(m)
    for fig in ("static_curves.png", "static_views.png", "static_turntable.gif", "static_speed_accuracy.png",
                "pretrain_curves.png", "pretrain_views.png", "pretrain_tnerf_time.gif", "pretrain_dnerf_time.gif"):
        assert (repo / "reports/figures" / fig).stat().st_size > 200, fig
    assert "psnr_moving" in (repo / "reports/tables/pretrain.csv").read_text().splitlines()[0]
    shown = json.loads(dvc(repo, "metrics", "show", "--json").stdout)
    assert "nerf5d.json" in json.dumps(shown) and "dnerf.json" in json.dumps(shown)

    edit_params(repo, lambda p: p["train_static"]["variants"]["nerf3d"].update(width=12))
    assert set(json.loads(dvc(repo, "status", "eval_static", "eval_pretrain", "--with-deps", "--json").stdout)) == {
        "train_static@nerf3d", "eval_static"}
    edit_params(repo, lambda p: p["pretrain"]["models"]["dnerf"].update(deform_width=12))
    assert set(json.loads(dvc(repo, "status", "eval_static", "eval_pretrain", "--with-deps", "--json").stdout)) == {
        "train_static@nerf3d", "eval_static", "pretrain@dnerf", "eval_pretrain"}

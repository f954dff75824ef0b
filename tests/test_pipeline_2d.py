"""End to end: the repo's own dvc.yaml, tiny 2D-ablation params, caching and granular params."""
import json

import pandas as pd
import pytest

from tests.pipeline_utils import copy_repo, dvc, edit_params, ran_stages

pytestmark = pytest.mark.slow


def _tiny(params):
    params["data"]["image"] = "checkerboard"   # sharp edges: high frequencies that raw coordinates cannot fit
    params["data"]["image_size"] = 32
    params["ablate2d"]["train"].update(epochs=25, batch_size=128, lr=3e-3, lr_final=3e-4, precision="fp32", log_every=4)
    params["ablate2d"]["configs"] = {
        "pe": {"layers": 2, "width": 64, "freqs": 5, "pe": True},
        "nope": {"layers": 2, "width": 64, "freqs": 5, "pe": False},
    }


def test_ablate2d_pipeline(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    edit_params(repo, _tiny)

    first = dvc(repo, "repro", "table2d")
    assert set(ran_stages(first.stdout)) == {"prepare_image", "ablate2d@pe", "ablate2d@nope", "table2d"}

    table = pd.read_csv(repo / "reports/tables/ablation2d.csv")
    assert list(table.columns) == ["name", "layers", "width", "freqs", "pe", "params", "psnr", "psnr_report",
                                   "ssim", "train_seconds"]
    assert list(table["name"]) == ["pe", "nope"]
    by_name = table.set_index("name")
    assert by_name.loc["pe", "psnr"] > by_name.loc["nope", "psnr"] + 3.0
    assert (table["psnr_report"] - table["psnr"]).round(3).tolist() == [48.131, 48.131]
    metrics = json.loads((repo / "metrics/ablate2d.json").read_text())
    assert set(metrics) == {"pe", "nope"}
    assert (repo / "reports/figures/ablation2d_recon.png").stat().st_size > 1000
    assert (repo / "reports/figures/ablation2d_speed_accuracy.png").stat().st_size > 1000
    shown = dvc(repo, "metrics", "show", "--json")
    assert "ablate2d.json" in shown.stdout

    again = dvc(repo, "repro", "table2d")
    assert ran_stages(again.stdout) == []

    edit_params(repo, lambda p: p["ablate2d"]["configs"]["nope"].update(width=32))
    status = dvc(repo, "status", "table2d", "--with-deps", "--json")
    assert set(json.loads(status.stdout)) == {"ablate2d@nope", "table2d"}
    third = dvc(repo, "repro", "table2d")
    assert set(ran_stages(third.stdout)) == {"ablate2d@nope", "table2d"}
    assert pd.read_csv(repo / "reports/tables/ablation2d.csv").set_index("name").loc["nope", "width"] == 32

"""End to end: the repo's own dvc.yaml, tiny 2D-ablation params, caching and granular params (from the shared tiny
run: adding a seed runs that seed's fits only)."""
import json

import imageio.v3 as iio
import pandas as pd
import pytest

from tests.pipeline_utils import copy_run, dvc, edit_params, ran_stages, stale_stages

pytestmark = pytest.mark.slow


def test_ablate2d_pipeline(tmp_path, tiny_run):
    assert {"prepare_image", "ablate2d@pe-0", "ablate2d@nope-0", "table2d"} <= set(ran_stages(tiny_run.stdout))
    repo = copy_run(tiny_run, tmp_path / "repo")
    edit_params(repo, lambda p: p["ablate2d"].update(seeds=[0, 1]))

    first = dvc(repo, "repro", "table2d")
    assert set(ran_stages(first.stdout)) == {"ablate2d@pe-1", "ablate2d@nope-1", "table2d"}   # seed 0 is cached

    table = pd.read_csv(repo / "reports/tables/ablation2d.csv")
    assert list(table["name"]) == ["pe", "nope"] and (table["seeds"] == 2).all()
    by_name = table.set_index("name")
    assert by_name.loc["pe", "psnr"] > by_name.loc["nope", "psnr"] + 3.0       # checkerboard: edges need PE
    # every number of the table is the mean / sample std of the per-run metrics files
    runs = {f"{n}-{s}": json.loads((repo / f"metrics/ablate2d/{n}-{s}.json").read_text())
            for n in ("pe", "nope") for s in (0, 1)}
    for name in ("pe", "nope"):
        a, b = runs[f"{name}-0"]["psnr"], runs[f"{name}-1"]["psnr"]
        assert by_name.loc[name, "psnr"] == pytest.approx((a + b) / 2, abs=1e-4)
        assert by_name.loc[name, "psnr_std"] == pytest.approx(abs(a - b) / 2 ** 0.5, abs=1e-4)
        assert a != b                                                           # the seeds differ
    assert all(round(r["psnr_report"] - r["psnr"], 3) == 48.131 for r in runs.values())
    for fig in ("recon.png", "speed_accuracy.png"):
        img = iio.imread(repo / "reports/figures/ablate2d" / fig)
        assert img.ndim == 3 and min(img.shape[:2]) > 200 and img[..., :3].std() > 10, fig
    shown = json.loads(dvc(repo, "metrics", "show", "--json").stdout)
    assert "metrics/ablate2d/pe-0.json" in json.dumps(shown)

    again = dvc(repo, "repro", "table2d")
    assert ran_stages(again.stdout) == []

    edit_params(repo, lambda p: p["ablate2d"]["configs"]["nope"].update(width=32))
    assert stale_stages(repo, "table2d") == {"ablate2d@nope-0", "ablate2d@nope-1", "table2d"}
    third = dvc(repo, "repro", "table2d")
    assert set(ran_stages(third.stdout)) == {"ablate2d@nope-0", "ablate2d@nope-1", "table2d"}
    assert pd.read_csv(repo / "reports/tables/ablation2d.csv").set_index("name").loc["nope", "width"] == 32

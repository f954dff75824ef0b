"""bench.estimate_without_bf16: each stage family lands in its group and is scaled by that group's ratio; the
README's estimated minutes refuse an estimate of another run than the timed one it sits beside."""
from __future__ import annotations

import json

import pytest

from bench.estimate_without_bf16 import RATIOS, estimate
from nerfpipe.pipeline import readme


def test_each_family_is_scaled_by_its_groups_ratio():
    run = {"cpu_model": "AMD EPYC", "precision_auto": "bf16",
           "families": {"pretrain": {"seconds": 600.0}, "finetune_mse": {"seconds": 120.0},
                        "eval_static": {"seconds": 300.0}, "weightmap_delta": {"seconds": 60.0},
                        "report": {"seconds": 30.0}, "a_new_family": {"seconds": 30.0}}}
    result = estimate(run)
    assert result["measured_minutes"] == {"training": 12.0, "evaluations and maps": 6.0, "the rest": 1.0}
    assert result["estimated_minutes"] == pytest.approx({"training": 12.0 * RATIOS["training"],
                                                         "evaluations and maps": 6.0 * RATIOS["evaluations and maps"],
                                                         "the rest": 1.0 * RATIOS["the rest"]})
    assert result["measured_total_minutes"] == pytest.approx(19.0)
    assert result["estimated_total_minutes"] == pytest.approx(sum(result["estimated_minutes"].values()))


def test_the_readme_refuses_an_estimate_of_another_run(tmp_path):
    (tmp_path / "estimate.json").write_text(json.dumps({"run": "bench/results/old.json",
                                                         "estimated_total_minutes": 100.4}))
    assert readme._estimated_minutes(tmp_path, "estimate.json", "bench/results/old.json") == "100"
    with pytest.raises(ValueError, match="estimates bench/results/old.json, not bench/results/new.json"):
        readme._estimated_minutes(tmp_path, "estimate.json", "bench/results/new.json")

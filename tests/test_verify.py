"""`make verify`'s comparison: the prediction interval by hand, each outcome against constructed committed metrics
files (timings ignored, a member's seeds told apart from a longer member name), and the stage names it accepts."""
import json
import math

import pytest

from nerfpipe.pipeline.verify import IDENTICAL, NO_SPREAD, OUTSIDE, WITHIN, compare, parse_stage, prediction_interval


def test_the_prediction_interval_by_hand():
    # 10 and 12: mean 11, s = sqrt(2), t(0.975, 1) = 12.7062047; sqrt(2) * sqrt(1 + 1/2) = sqrt(3)
    low, high = prediction_interval([10.0, 12.0])
    assert low == pytest.approx(11 - 12.7062047 * math.sqrt(3), abs=1e-6)
    assert high == pytest.approx(11 + 12.7062047 * math.sqrt(3), abs=1e-6)
    # 1, 2, 3: s = 1, t(0.975, 2) = 4.3026527, sqrt(1 + 1/3)
    assert prediction_interval([1.0, 2.0, 3.0])[1] == pytest.approx(2 + 4.3026527 * math.sqrt(4 / 3), abs=1e-6)
    assert all(math.isnan(v) for v in prediction_interval([5.0]))


def _write(root, rel, data):
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))


def test_each_outcome_against_the_committed_seeds(tmp_path):
    committed = tmp_path / "committed"
    _write(committed, "metrics/static/nerf5d-0.json", {"psnr": 24.0, "ssim": 0.90, "psnr_moving": 17.0,
                                                        "train_seconds": 60.0})
    _write(committed, "metrics/static/nerf5d-1.json", {"psnr": 24.4, "ssim": 0.91, "train_seconds": 61.0})
    _write(committed, "metrics/static/nerf5d_nope-0.json", {"psnr": 8.7, "ssim": 0.36})    # another member
    rerun = {"metrics/static/nerf5d-0.json": {"psnr": 24.0, "ssim": 0.95, "psnr_moving": 16.0, "train_seconds": 30.0,
                                              "precision": "fp32"}}
    checks = {c.key: c for c in compare(rerun, committed)}
    assert set(checks) == {"psnr", "ssim", "psnr_moving"}                   # timings are not compared
    assert checks["psnr"].outcome == IDENTICAL and checks["psnr"].seeds == (24.0, 24.4)
    # ssim: 0.905 +- 12.706 * 0.00707 * 1.2247 = [0.795, 1.015]: 0.95 is within; the no-PE member's 0.36 not a seed
    assert checks["ssim"].outcome == WITHIN and checks["ssim"].seeds == (0.90, 0.91)
    assert checks["psnr_moving"].outcome == NO_SPREAD                       # one committed seed has it
    (far,) = compare({"metrics/static/nerf5d-0.json": {"psnr": 29.0}}, committed)
    low, high = far.interval                                             # 24.2 +- 12.706 * 0.2828 * 1.2247 = 28.60
    assert far.outcome == OUTSIDE and high == pytest.approx(24.2 + 12.7062047 * 0.4 / math.sqrt(2) * math.sqrt(1.5))


def test_the_stages_it_can_verify():
    assert parse_stage("ablate2d@w64-0") == ("ablate2d", "w64", 0)
    assert parse_stage("pretrain@dnerf_zero_t4-1") == ("pretrain", "dnerf_zero_t4", 1)
    for bad in ("eval_static", "train_static@nerf5d", "finetune_uniform@dnerf-0-0"):
        with pytest.raises(ValueError, match=rf"cannot verify stage '{bad}': name a run of ablate2d, train_static, "
                                             r"pretrain as dvc.lock does"):
            parse_stage(bad)

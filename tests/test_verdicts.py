"""The verdict rule: paired differences over seeds against twice their standard error and a floor."""
import math

import pytest

from nerfpipe.evaluation import verdicts


def test_paired_difference_and_standard_error_by_hand():
    d = verdicts.difference([20.0, 21.0, 22.0], [19.0, 19.5, 20.0], "psnr")
    # per-seed differences 1.0, 1.5, 2.0: mean 1.5, sample std 0.5, se 0.5 / sqrt(3)
    assert d.mean == pytest.approx(1.5) and d.se == pytest.approx(0.5 / math.sqrt(3)) and d.n == 3
    assert verdicts.better(d) == "holds" and verdicts.worse(d) == "does not hold"
    assert verdicts.no_difference(d) == "does not hold"


def test_noise_floor_and_spread_decide_within_noise():
    wide = verdicts.difference([20.0, 22.0], [20.5, 20.5], "psnr")       # +/-: mean 0.5, se 1.0
    assert verdicts.better(wide) == "within noise" and verdicts.no_difference(wide) == "holds"
    tiny = verdicts.difference([20.05, 20.06], [20.0, 20.0], "psnr")     # consistent but below the 0.1 dB floor
    assert tiny.mean < verdicts.FLOORS["psnr"] and verdicts.better(tiny) == "within noise"
    reversed_ = verdicts.difference([19.0, 19.1], [20.0, 20.05], "psnr")
    assert verdicts.better(reversed_) == "does not hold"
    one = verdicts.difference([25.0], [20.0], "psnr")                    # one seed: no standard error
    assert math.isnan(one.se) and verdicts.better(one) == "within noise"
    assert verdicts.better(verdicts.difference([], [], "psnr")) == "not measured"


def test_chains_hold_only_when_every_step_does():
    up = verdicts.difference([2.0, 2.1], [1.0, 1.05], "psnr")
    flat = verdicts.difference([1.0, 1.2], [1.1, 1.1], "psnr")
    down = verdicts.difference([0.0, 0.05], [1.0, 1.0], "psnr")
    assert verdicts.chain([up, up]) == "holds"
    assert verdicts.chain([up, flat]) == "within noise"
    assert verdicts.chain([up, down]) == "does not hold"


def test_floors_per_metric_and_formatting():
    assert verdicts.floor_for("psnr_moving") == verdicts.FLOORS["psnr"]
    assert verdicts.floor_for("ssim_static") == verdicts.FLOORS["ssim"]
    assert verdicts.floor_for("detail_moving") == verdicts.FLOORS["detail"]
    assert verdicts.fmt(verdicts.difference([20.0, 21.0], [19.0, 19.5], "psnr"), "psnr") == "+1.25 dB ± 0.25 (se), 2 seeds"
    with pytest.raises(ValueError, match="paired values need the same seeds"):
        verdicts.difference([1.0, 2.0], [1.0], "psnr")

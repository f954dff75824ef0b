"""The verdict rule: paired differences over seeds, their 95 % t-interval (n - 1 degrees of freedom) off 0, and an
equivalence margin from three seeds before "no difference" can hold."""
import math

import pytest

from nerfpipe.evaluation import verdicts

# two-sided 95 % quantiles of Student's t from a printed table (Fisher & Yates), by degrees of freedom
T_TABLE = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 9: 2.262, 29: 2.045}


@pytest.mark.parametrize("df", sorted(T_TABLE))
def test_the_t_quantile_is_the_tables(df):
    assert verdicts.t_quantile(df + 1) == pytest.approx(T_TABLE[df], abs=5e-4)


def test_paired_difference_and_interval_by_hand():
    d = verdicts.difference([20.0, 21.0, 22.0], [19.0, 19.5, 20.0], "psnr")
    # per-seed differences 1.0, 1.5, 2.0: mean 1.5, sample std 0.5, se 0.5 / sqrt(3), t(0.975, 2) = 4.303
    assert d.mean == pytest.approx(1.5) and d.se == pytest.approx(0.5 / math.sqrt(3)) and d.n == 3
    half = 4.303 * 0.5 / math.sqrt(3)                                       # 1.242
    assert d.half_width == pytest.approx(half, rel=1e-3)
    assert d.interval[0] == pytest.approx(1.5 - half, rel=1e-3) and d.detectable == pytest.approx(half, rel=1e-3)
    assert verdicts.better(d) == "holds" and verdicts.worse(d) == "does not hold"
    assert verdicts.no_difference(d) == "does not hold"
    assert verdicts.fmt(d, "psnr") == "+1.50 dB, 95 % CI [+0.26, +2.74], 3 seeds, detectable 1.24"


def test_two_seeds_need_a_difference_far_beyond_twice_the_standard_error():
    # differences 1.0 and 1.5: se 0.25, so twice the se (0.5) is exceeded, but t(0.975, 1) * se = 3.18 is not
    d = verdicts.difference([20.0, 21.0], [19.0, 19.5], "psnr")
    assert d.mean > 2 * d.se and verdicts.better(d) == "within noise"
    assert d.detectable == pytest.approx(12.706 * 0.25, rel=1e-3)
    steady = verdicts.difference([21.0, 22.0], [19.0, 19.98], "psnr")     # differences 2.0 and 2.02: se 0.01
    assert verdicts.better(steady) == "holds"


def test_two_seeds_that_happen_to_agree_cannot_show_no_difference():
    close_two = verdicts.difference([20.01, 20.02], [20.0, 20.0], "psnr")
    assert -1.0 < close_two.interval[0] and close_two.interval[1] < 1.0      # inside the +-1 dB margin
    assert verdicts.no_difference(close_two) == "within noise"
    close_three = verdicts.difference([20.01, 20.02, 20.015], [20.0, 20.0, 20.0], "psnr")
    assert verdicts.no_difference(close_three) == "holds"


def test_the_interval_decides_whatever_the_size_of_the_difference():
    wide = verdicts.difference([20.0, 22.0, 21.0], [20.5, 20.5, 20.5], "psnr")
    assert verdicts.better(wide) == "within noise"
    assert verdicts.no_difference(wide) == "within noise"          # the interval reaches beyond 10 floors (1 dB)
    close = verdicts.difference([20.0, 20.02, 20.01], [20.0, 20.0, 20.0], "psnr")
    assert verdicts.no_difference(close) == "holds"                # the whole interval within +-1 dB

    tiny = verdicts.difference([20.05, 20.06, 20.055], [20.0, 20.0, 20.0], "psnr")   # consistent, below 0.1 dB
    assert tiny.mean < verdicts.FLOORS["psnr"] and verdicts.better(tiny) == "holds"
    assert verdicts.no_difference(tiny) == "holds"                 # better, and by less than the 1 dB margin
    step = verdicts.difference([21.0, 21.3, 21.6], [20.0, 20.0, 20.0], "psnr")     # 1.3 dB, CI [0.55, 2.05]
    assert verdicts.no_difference(step) == "does not hold"
    reversed_ = verdicts.difference([19.0, 19.1, 19.05], [20.0, 20.05, 20.02], "psnr")
    assert verdicts.better(reversed_) == "does not hold"
    one = verdicts.difference([25.0], [20.0], "psnr")              # one seed: no interval
    assert math.isnan(one.se) and verdicts.better(one) == "within noise" and verdicts.no_difference(one) == "within noise"
    assert verdicts.better(verdicts.difference([], [], "psnr")) == "not measured"


def test_chains_hold_only_when_every_step_does():
    up = verdicts.difference([2.0, 2.1, 2.05], [1.0, 1.05, 1.02], "psnr")
    flat = verdicts.difference([1.0, 1.2, 1.1], [1.1, 1.1, 1.1], "psnr")
    down = verdicts.difference([0.0, 0.05, 0.02], [1.0, 1.0, 1.0], "psnr")
    assert verdicts.chain([up, up]) == "holds"
    assert verdicts.chain([up, flat]) == "within noise"
    assert verdicts.chain([up, down]) == "does not hold"


def test_floors_per_metric_and_formatting():
    assert verdicts.floor_for("psnr_moving") == verdicts.FLOORS["psnr"]
    assert verdicts.floor_for("ssim_static") == verdicts.FLOORS["ssim"]
    assert verdicts.floor_for("detail_moving") == verdicts.FLOORS["detail"]
    assert verdicts.fmt(verdicts.difference([25.0], [20.0], "psnr"), "psnr") == "+5.00 dB, 1 seed"
    with pytest.raises(ValueError, match="paired values need the same seeds"):
        verdicts.difference([1.0, 2.0], [1.0], "psnr")


def test_pairs_from_several_pretrained_starts_are_called_only_where_every_start_agrees():
    gains = [1.0, 1.01, 0.99, 1.0, 1.02, -0.05]                   # five pairs from start 0, one from start 1
    a = [20.0 + g for g in gains]
    b = [20.0] * 6
    pooled = verdicts.difference(a, b, "psnr")
    assert verdicts.better(pooled) == "holds"                      # 0.83 dB, 95 % CI half-width 0.43
    split = verdicts.difference(a, b, "psnr", starts=[0, 0, 0, 0, 0, 1])
    assert split.mean == pytest.approx(pooled.mean) and split.half_width == pytest.approx(pooled.half_width)
    assert split.by_start == pytest.approx((1.004, -0.05))
    assert verdicts.better(split) == "within noise" and verdicts.worse(split) == "within noise"
    agree = verdicts.difference(a[:5] + [21.0], b, "psnr", starts=[0, 0, 0, 1, 1, 1])
    assert agree.by_start == pytest.approx((1.0, 1.0066667)) and verdicts.better(agree) == "holds"   # CI [0.992, 1.014]
    assert verdicts.fmt(agree, "psnr").startswith(
        "+1.00 dB, 95 % CI [+0.99, +1.01], 6 runs from 2 pretrained starts (by start +1.00 / +1.01), detectable")
    one_start = verdicts.difference(a, b, "psnr", starts=[0] * 6)   # one start: the plain rule
    assert one_start.by_start == () and verdicts.better(one_start) == "holds"



def test_two_draws_of_one_effect_at_the_floor_agree():
    """The MSE sampler's PSNR loss on two CPU kinds (docs/results/cross-cpu.md): -0.09 dB, CI [-0.14, -0.04] in bf16
    and -0.18, CI [-0.30, -0.06] in fp32, 6 pairs from 2 starts each; one mean either side of the 0.1 dB floor."""
    starts = [0, 0, 0, 1, 1, 1]
    bf16 = verdicts.difference([-0.10, -0.15, -0.14, -0.03, -0.06, -0.06], [0.0] * 6, "psnr", starts)
    fp32 = verdicts.difference([-0.05, -0.10, -0.09, -0.22, -0.32, -0.30], [0.0] * 6, "psnr", starts)
    assert bf16.interval[1] < 0 and fp32.interval[1] < 0
    assert abs(bf16.mean) < verdicts.FLOORS["psnr"] < abs(fp32.mean)
    assert verdicts.worse(bf16) == verdicts.worse(fp32) == "holds"

"""Pixel samplers: draws follow the MSE weights (chi-square), the delta sampler puts `mix` of every batch inside
its mask, the uniform floor, and every fallback to uniform instead of a crash or NaN probabilities."""
import math

import pytest
import torch

from nerfpipe.nerf.pixel_samplers import MaskSampler, PixelSampler, WeightedSampler

# chi-square 0.999 quantiles (tables): 11 and 3 degrees of freedom
CHI2_999 = {11: 31.264, 3: 16.266}


def _counts(sampler, n_batches, n_pixels):
    draws = torch.cat([sampler.sample() for _ in range(n_batches)])
    return torch.bincount(draws, minlength=n_pixels).double(), draws.numel()


def _chi2(observed, probs, n):
    expected = n * probs
    return float(((observed - expected) ** 2 / expected).sum())


def test_mse_draws_follow_the_weights():
    weights = torch.tensor([1.0, 4.0, 0.5, 2.0, 8.0, 1.0, 3.0, 0.25, 6.0, 1.5, 2.5, 5.0])
    sampler = WeightedSampler(weights, 512, torch.Generator().manual_seed(0))
    observed, n = _counts(sampler, 100, 12)
    probs = (weights / weights.sum()).double()
    assert _chi2(observed, probs, n) < CHI2_999[11]
    # a sampler that ignored the weights would be far off: uniform probabilities give a huge statistic
    assert _chi2(observed, torch.full((12,), 1 / 12, dtype=torch.float64), n) > 100 * CHI2_999[11]
    torch.testing.assert_close(sampler.probabilities(), probs)


def test_uniform_fraction_mixes_a_uniform_floor_into_the_weights():
    weights = torch.tensor([0.0, 0.0, 1.0, 3.0])
    sampler = WeightedSampler(weights, 400, torch.Generator().manual_seed(1), uniform_fraction=0.5)
    observed, n = _counts(sampler, 200, 4)
    probs = 0.5 * torch.full((4,), 0.25, dtype=torch.float64) + 0.5 * (weights / weights.sum()).double()
    assert _chi2(observed, probs, n) < CHI2_999[3]
    assert observed[0] > 0 and observed[1] > 0              # zero-weight pixels are still visited


def test_delta_draws_mix_of_every_batch_inside_the_mask():
    mask = torch.zeros(1000, dtype=torch.bool)
    mask[100:150] = True                                     # 5 % of the pixels
    for mix in (0.5, 0.2, 1.0, 0.0):
        sampler = MaskSampler(mask, 64, torch.Generator().manual_seed(2), mix=mix)
        for _ in range(20):
            idx = sampler.sample()
            assert int(mask[idx].sum()) == round(mix * 64)   # exactly, in every batch
    # inside the mask the draw is uniform over its pixels
    sampler = MaskSampler(mask, 1000, torch.Generator().manual_seed(3), mix=1.0)
    counts = torch.bincount(torch.cat([sampler.sample() for _ in range(50)]), minlength=1000)[100:150].double()
    assert _chi2(counts, torch.full((50,), 1 / 50, dtype=torch.float64), int(counts.sum())) < 86.66  # chi2(49) 0.999
    floor = MaskSampler(mask, 100, torch.Generator().manual_seed(4), mix=0.5, uniform_fraction=0.2)
    assert floor.n_uniform == 20 and floor.n_inside == 40 and floor.n_outside == 40


@pytest.mark.parametrize("weights, reason", [(torch.zeros(10), "all weights zero"),
                                             (torch.tensor([1.0] * 9 + [math.nan]), "not finite"),
                                             (torch.tensor([1.0] * 9 + [math.inf]), "not finite"),
                                             (torch.tensor([1.0] * 9 + [-1.0]), "negative")])
def test_weight_maps_that_cannot_guide_fall_back_to_uniform(weights, reason):
    sampler = WeightedSampler(weights, 256, torch.Generator().manual_seed(5))
    assert reason in sampler.fallback and sampler.describe()["fallback"] == sampler.fallback
    probs = sampler.probabilities()
    assert torch.isfinite(probs).all() and torch.allclose(probs, torch.full((10,), 0.1, dtype=torch.float64))
    idx = sampler.sample()
    assert idx.shape == (256,) and 0 <= int(idx.min()) and int(idx.max()) < 10


@pytest.mark.parametrize("mask, reason", [(torch.zeros(50, dtype=torch.bool), "mask empty"),
                                          (torch.ones(50, dtype=torch.bool), "mask covers every pixel")])
def test_empty_or_full_masks_fall_back_to_uniform(mask, reason):
    sampler = MaskSampler(mask, 200, torch.Generator().manual_seed(6), mix=0.5)
    assert reason in sampler.fallback
    counts = torch.bincount(sampler.sample(), minlength=50)
    assert (counts > 0).sum() > 40                           # spread over the whole frame, not a crash


def test_a_refreshed_map_is_carried_by_the_sampler_state():
    a = WeightedSampler(torch.ones(6), 32, torch.Generator().manual_seed(7))
    assert a.state() == {}                                   # the initial map comes from the weight-map stage
    a.refresh(torch.tensor([0.0, 0.0, 0.0, 1.0, 1.0, 2.0]))
    b = WeightedSampler(torch.ones(6), 32, torch.Generator().manual_seed(7))
    b.restore(a.state())
    torch.testing.assert_close(b.probabilities(), a.probabilities(), atol=1e-7, rtol=0)
    assert int(b.sample().min()) >= 3


def test_samplers_reject_bad_arguments():
    with pytest.raises(ValueError, match="mix must be in"):
        MaskSampler(torch.zeros(4, dtype=torch.bool), 8, torch.Generator(), mix=1.5)
    with pytest.raises(ValueError, match="uniform_fraction must be in"):
        WeightedSampler(torch.ones(4), 8, torch.Generator(), uniform_fraction=-0.1)
    with pytest.raises(ValueError, match="one per training pixel"):
        WeightedSampler(torch.ones(4), 8, torch.Generator()).set_weights(torch.ones(5))
    with pytest.raises(ValueError, match="batch must be >= 1"):
        PixelSampler(10, 0, torch.Generator())


def test_the_time_curriculum_opens_the_frames_in_time_order():
    from nerfpipe.nerf.pixel_samplers import TimeCurriculumSampler
    times = torch.tensor([0.9, 0.0, 0.5, 0.1, 0.3, 0.7, 0.2, 1.0, 0.4, 0.6])   # frame f at times[f], shuffled
    pixels = 4
    s = TimeCurriculumSampler(times, pixels, batch=256, steps=10, generator=torch.Generator().manual_seed(0))
    by_time = torch.argsort(times)                                        # frames from t = 0 on
    for step in range(12):
        k = s.frames_open()
        assert k == (10 if step >= 10 else max(3, step))                  # step / 10 * 10 frames, at least 3
        frames = set((s.sample() // pixels).tolist())
        assert frames <= set(by_time[:k].tolist())                        # only the k earliest frames
    s2 = TimeCurriculumSampler(times, pixels, 64, 10, torch.Generator().manual_seed(0), one_frame=True)
    assert len(set((s2.sample() // pixels).tolist())) == 1                # one frame per batch, as the official code
    s2.restore({"step": 7})
    assert s2.frames_open() == 7 and s2.state() == {"step": 7}

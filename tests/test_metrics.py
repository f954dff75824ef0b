import math

import numpy as np
import pytest

from nerfpipe.image import metrics


def test_report_offset_is_20_log10_255():
    rng = np.random.default_rng(0)
    a, b = rng.random((16, 16, 3)), rng.random((16, 16, 3))
    assert metrics.psnr_report(a, b) - metrics.psnr(a, b) == pytest.approx(48.1308, abs=1e-4)


def test_psnr_known_noise():
    # constant error 0.1 everywhere: MSE 0.01 -> 20 dB
    a = np.full((8, 8, 3), 0.5)
    assert metrics.psnr(a + 0.1, a) == pytest.approx(20.0, abs=1e-9)
    # +-e random signs: MSE e^2
    rng = np.random.default_rng(1)
    signs = rng.choice([-1.0, 1.0], size=a.shape)
    assert metrics.psnr(a + 0.03 * signs, a) == pytest.approx(-20 * math.log10(0.03), abs=1e-9)


def test_identical_images():
    a = np.random.default_rng(2).random((20, 20, 3))
    assert metrics.psnr(a, a) == math.inf
    assert metrics.ssim(a, a) == pytest.approx(1.0, abs=1e-12)


def test_ssim_of_constant_offset_matches_luminance_term():
    # for constant images x=mu_x, y=mu_y, SSIM = (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1) (contrast term is 1)
    x, y = np.full((32, 32), 0.4), np.full((32, 32), 0.6)
    c1 = (0.01 * 1.0) ** 2
    expected = (2 * 0.4 * 0.6 + c1) / (0.4 ** 2 + 0.6 ** 2 + c1)
    assert metrics.ssim(x, y) == pytest.approx(expected, rel=1e-9)


def test_ssim_drops_with_noise():
    rng = np.random.default_rng(3)
    a = rng.random((32, 32, 3))
    noisy = np.clip(a + rng.normal(0, 0.2, a.shape), 0, 1)
    assert metrics.ssim(noisy, a) < 0.9


def test_masked_psnr_and_shape_errors():
    a = np.zeros((4, 4, 3))
    b = a.copy()
    b[0, 0] = 0.5
    mask = np.zeros((4, 4), bool)
    mask[0, 0] = True
    assert metrics.psnr_masked(b, a, mask) == pytest.approx(-10 * math.log10(0.25))
    assert math.isnan(metrics.psnr_masked(b, a, np.zeros((4, 4), bool)))
    with pytest.raises(ValueError, match="shape"):
        metrics.psnr(np.zeros((4, 4, 3)), np.zeros((4, 5, 3)))


def test_integer_images_are_refused_not_scored_with_peak_one():
    import torch
    a = np.full((8, 8, 3), 200, np.uint8)
    with pytest.raises(TypeError, match=r"pred: expected floating-point data in \[0, 1\], got dtype uint8"):
        metrics.psnr(a, a.astype(np.float32) / 255)
    with pytest.raises(TypeError, match="got dtype torch.uint8"):
        metrics.ssim(torch.zeros(16, 16, 3, dtype=torch.uint8), np.zeros((16, 16, 3)))


def test_masked_ssim_averages_the_same_interior_as_whole_image_ssim():
    rng = np.random.default_rng(4)
    a = rng.random((40, 40, 3))
    b = np.clip(a + rng.normal(0, 0.1, a.shape), 0, 1)
    whole = metrics.ssim(a, b)
    everything = np.ones((40, 40), bool)
    assert metrics.ssim(a, b, mask=everything) == pytest.approx(whole, rel=1e-12)
    # moving and static halves pool back to the whole-image value, weighted by their interior pixel counts
    m = rng.random((40, 40)) < 0.3
    inner = slice(5, 35)                                  # 11x11 window: skimage drops a 5-pixel border
    n_in, n_out = m[inner, inner].sum(), (~m)[inner, inner].sum()
    pooled = (n_in * metrics.ssim(a, b, mask=m) + n_out * metrics.ssim(a, b, mask=~m)) / (n_in + n_out)
    assert pooled == pytest.approx(whole, rel=1e-9)
    # a mask that only covers the border has no pixel in the averaged interior
    ring = np.zeros((40, 40), bool)
    ring[:5] = True
    assert math.isnan(metrics.ssim(a, b, mask=ring))

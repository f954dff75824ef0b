"""Perceptual and detail metrics (no downloaded weights): perfect for identical images, worse the more a textured
image is blurred, equal to an independent numpy computation on a fixed pair, and a clear error for images too small
for a multi-scale metric."""
import math

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter
from scipy.signal import convolve2d

from nerfpipe.image import metrics


def _texture(size=64, seed=0) -> np.ndarray:
    """A textured colour image in [0, 1]: sinusoids of several frequencies plus smooth noise."""
    yy, xx = np.mgrid[:size, :size] / size
    rng = np.random.default_rng(seed)
    base = 0.5 + 0.2 * np.sin(2 * np.pi * 6 * xx) * np.cos(2 * np.pi * 4 * yy) + 0.1 * np.sin(2 * np.pi * 17 * (xx + yy))
    noise = gaussian_filter(rng.random((size, size, 3)), (1.0, 1.0, 0))
    return np.clip(base[..., None] * np.array([1.0, 0.8, 0.6]) + 0.3 * (noise - 0.5), 0, 1)


def _blur(img, sigma):
    return gaussian_filter(img, (sigma, sigma, 0), mode="reflect")


@pytest.mark.parametrize("name", metrics.PERCEPTUAL)
def test_identical_images_score_perfectly(name):
    img = _texture()
    assert metrics.PERCEPTUAL_FUNCTIONS[name](img, img) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("name", metrics.PERCEPTUAL)
def test_more_blur_scores_worse(name):
    img = _texture()
    scores = [metrics.PERCEPTUAL_FUNCTIONS[name](_blur(img, s), img) for s in (0.5, 1.0, 2.0, 4.0)]
    assert all(a > b for a, b in zip(scores, scores[1:])), scores
    assert scores[0] < 1.0


# ---------------------------------------------------------------- independent computations (numpy / scipy)

def _gauss(size, sigma):
    ax = np.arange(size) - (size - 1) / 2
    g = np.exp(-(ax[:, None] ** 2 + ax[None, :] ** 2) / (2 * sigma ** 2))
    return g / g.sum()


def _ssim_terms(x, y, c1=1e-4, c2=9e-4):
    """SSIM index and contrast-structure maps with an 11-tap Gaussian (sigma 1.5), each channel padded by
    reflection (no edge repeat) so the maps keep the image size; cs is then cropped by the pad (torchmetrics)."""
    k, pad = _gauss(11, 1.5), 5
    filt = lambda a: convolve2d(np.pad(a, pad, mode="reflect"), k, mode="valid")
    ssim_maps, cs_maps = [], []
    for c in range(x.shape[-1]):
        a, b = x[..., c], y[..., c]
        mu_a, mu_b = filt(a), filt(b)
        var_a = np.maximum(filt(a * a) - mu_a ** 2, 0)
        var_b = np.maximum(filt(b * b) - mu_b ** 2, 0)
        cov = filt(a * b) - mu_a * mu_b
        cs = (2 * cov + c2) / (var_a + var_b + c2)
        ssim_maps.append((2 * mu_a * mu_b + c1) / (mu_a ** 2 + mu_b ** 2 + c1) * cs)
        cs_maps.append(cs[pad:-pad, pad:-pad])
    return np.mean(ssim_maps), np.mean(cs_maps)


def _msssim_numpy(x, y, betas):
    value = 1.0
    for j, beta in enumerate(betas):
        ssim, cs = _ssim_terms(x, y)
        value *= (ssim if j == len(betas) - 1 else max(cs, 0.0)) ** beta
        h, w = (x.shape[0] // 2) * 2, (x.shape[1] // 2) * 2          # 2x2 average pooling drops an odd edge
        x = x[:h, :w].reshape(h // 2, 2, w // 2, 2, -1).mean(axis=(1, 3))
        y = y[:h, :w].reshape(h // 2, 2, w // 2, 2, -1).mean(axis=(1, 3))
    return value


def _vif_numpy(x, y, sigma_n_sq=2.0):
    """VIF-P (Sheikh and Bovik 2006, as sewar): 4 scales, Gaussian windows of 2^(4-s)+1 taps (sd = taps / 5),
    'valid' filtering, subsampling by 2 after filtering at every scale after the first; channels averaged."""
    eps = 1e-10
    ratios = []
    for c in range(x.shape[-1]):
        ref, dist = y[..., c] * 255.0, x[..., c] * 255.0
        num = den = 0.0
        for scale in range(4):
            n = 2 ** (4 - scale) + 1
            k = _gauss(n, n / 5)
            if scale > 0:
                ref = convolve2d(ref, k, mode="valid")[::2, ::2]
                dist = convolve2d(dist, k, mode="valid")[::2, ::2]
            mu1, mu2 = convolve2d(ref, k, mode="valid"), convolve2d(dist, k, mode="valid")
            s1 = np.maximum(convolve2d(ref * ref, k, mode="valid") - mu1 ** 2, 0)
            s2 = np.maximum(convolve2d(dist * dist, k, mode="valid") - mu2 ** 2, 0)
            s12 = convolve2d(ref * dist, k, mode="valid") - mu1 * mu2
            g = s12 / (s1 + eps)
            sv = s2 - g * s12
            g = np.where(s1 < eps, 0, g)
            sv = np.where(s1 < eps, s2, sv)
            s1 = np.where(s1 < eps, 0, s1)
            g = np.where(s2 < eps, 0, g)
            sv = np.where(s2 < eps, 0, sv)
            sv = np.where(g < 0, s2, sv)
            g = np.where(g < 0, 0, g)
            sv = np.maximum(sv, eps)
            num += np.sum(np.log10(1 + g ** 2 * s1 / (sv + sigma_n_sq)))
            den += np.sum(np.log10(1 + s1 / sigma_n_sq))
        ratios.append(num / den)
    return float(np.mean(ratios))


def test_metrics_agree_with_independent_computations():
    ref = _texture(48, seed=1)
    dist = np.clip(_blur(ref, 0.8) + np.random.default_rng(2).normal(0, 0.02, ref.shape), 0, 1)
    assert metrics.msssim(dist, ref) == pytest.approx(_msssim_numpy(dist, ref, metrics.MSSSIM_BETAS), rel=1e-6)
    assert metrics.vif(dist, ref) == pytest.approx(_vif_numpy(dist, ref), rel=1e-6)
    # detail by hand: a single bright pixel in the render has Laplacian energy 1 + 4 * 1 + 16 ... at its neighbours
    truth = np.zeros((5, 5, 3))
    truth[2, 2] = 1.0                                   # Laplacian of one impulse: -4 at it, 1 at its 4 neighbours
    half = truth * 0.5
    assert metrics.detail(half, truth) == pytest.approx(0.25)            # energy scales with the square
    assert metrics.detail(truth, truth, mask=np.ones((5, 5), bool)) == 1.0
    assert math.isnan(metrics.detail(truth, np.zeros((5, 5, 3))))         # no detail in the truth at all
    # not just any quadratic energy: the 5-point Laplacian of the grey image, summed over the interior 3x3, by hand.
    # truth: one impulse at (2, 2) -> -4 there, 1 at its 4 neighbours: 16 + 4 = 20.
    # pred: impulses at (1, 1) and (2, 3) in the red channel only (grey 1/3): Laplacian x3 on the interior is
    #   (1,1) -4, (1,2) 1, (1,3) 1, (2,1) 1, (2,2) 1, (2,3) -4, (3,3) 1 -> 37, so the grey energy is 37 / 9.
    pred = np.zeros((5, 5, 3))
    pred[1, 1, 0] = pred[2, 3, 0] = 1.0
    assert metrics.detail(pred, truth) == pytest.approx(37 / 9 / 20)
    # masked to pixels (1, 1) and (1, 2): pred 16/9 + 1/9, truth 0 + 1
    mask = np.zeros((5, 5), bool)
    mask[1, 1:3] = True
    assert metrics.detail(pred, truth, mask=mask) == pytest.approx(17 / 9)


def test_too_small_images_get_a_clear_error():
    small = np.full((40, 40, 3), 0.5)
    with pytest.raises(ValueError, match=r"msssim needs images of at least 44x44 pixels, got 40x40"):
        metrics.msssim(small, small)
    with pytest.raises(ValueError, match=r"vif needs images of at least 41x41 pixels, got 32x32"):
        metrics.vif(small[:32, :32], small[:32, :32])
    with pytest.raises(ValueError, match="unknown perceptual metrics"):
        metrics.perceptual(small, small, ("lpips",))


def test_moving_variants_use_a_crop_around_the_mask():
    img = _texture(96)
    blurred = img.copy()
    blurred[20:60, 30:70] = _blur(img, 2.0)[20:60, 30:70]        # only the "moving" region is blurry
    mask = np.zeros((96, 96), bool)
    mask[30:50, 40:60] = True
    box = metrics.moving_crop(mask, 96, 96, 48)
    assert box == (16, 26, 64, 74)                               # a 48 px square centred on the mask's box
    out = metrics.perceptual(blurred, img, metrics.PERCEPTUAL, mask=mask, crop=box)
    for name in metrics.PERCEPTUAL:
        assert out[f"{name}_moving"] < out[name] < 1.0, name     # the crop sees the blur more than the frame

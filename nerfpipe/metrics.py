"""Image metrics on [0, 1] data: PSNR (peak 1), the report's PSNR convention (peak 255), SSIM."""
from __future__ import annotations

import math

import numpy as np
import torch
from skimage.metrics import structural_similarity

# The report computed 10*log10(255^2 / MSE) on [0, 1] images: a constant offset above standard PSNR.
REPORT_PSNR_OFFSET_DB = 20.0 * math.log10(255.0)  # 48.1308 dB


def _as_numpy(name: str, x) -> np.ndarray:
    """float64 copy of a float image; integer images are refused (their peak is 255 or 65535, not 1)."""
    if isinstance(x, torch.Tensor):
        if not x.is_floating_point():
            raise TypeError(f"{name}: expected floating-point data in [0, 1], got dtype {x.dtype}; "
                            f"convert integer images first (e.g. uint8 / 255)")
        x = x.detach().float().cpu().numpy()
    x = np.asarray(x)
    if not np.issubdtype(x.dtype, np.floating):
        raise TypeError(f"{name}: expected floating-point data in [0, 1], got dtype {x.dtype}; "
                        f"convert integer images first (e.g. uint8 / 255)")
    return x.astype(np.float64, copy=False)


def _check_pair(pred, target) -> tuple[np.ndarray, np.ndarray]:
    p, t = _as_numpy("pred", pred), _as_numpy("target", target)
    if p.shape != t.shape:
        raise ValueError(f"pred has shape {p.shape} but target has shape {t.shape}")
    if p.size == 0:
        raise ValueError("pred and target are empty")
    return p, t


def mse(pred, target) -> float:
    p, t = _check_pair(pred, target)
    return float(np.mean((p - t) ** 2))


def mse_to_psnr(value: float, peak: float = 1.0) -> float:
    if value <= 0.0:
        return math.inf
    return 10.0 * math.log10(peak * peak / value)


def psnr(pred, target) -> float:
    """Standard PSNR in dB for data in [0, 1] (peak 1)."""
    return mse_to_psnr(mse(pred, target))


def psnr_report(pred, target) -> float:
    """The report's convention: peak 255 on [0, 1] data, i.e. psnr + 48.13 dB."""
    return psnr(pred, target) + REPORT_PSNR_OFFSET_DB


def ssim(pred, target, mask=None) -> float:
    """SSIM with data range 1 on (H, W) or (H, W, C) images: 11x11 Gaussian window, sigma 1.5 (Wang et al. 2004).

    The mean leaves out a border of (window - 1) / 2 pixels, whose SSIM sees the padding (skimage's convention).
    With ``mask`` (H, W bool) the SSIM map is averaged over the masked pixels of that same interior, so whole,
    moving and static SSIM are means over the same pixels (NaN when no masked pixel is inside).
    """
    p, t = _check_pair(pred, target)
    if p.ndim not in (2, 3):
        raise ValueError(f"ssim expects (H, W) or (H, W, C) images, got shape {p.shape}")
    if min(p.shape[:2]) < 7:
        raise ValueError(f"ssim needs images of at least 7x7 pixels, got {p.shape[:2]}")
    win = 11 if min(p.shape[:2]) >= 11 else 7
    kwargs = dict(data_range=1.0, gaussian_weights=True, sigma=1.5, use_sample_covariance=False, win_size=win)
    if p.ndim == 3:
        kwargs["channel_axis"] = -1
    value, smap = structural_similarity(p, t, full=True, **kwargs)
    if mask is None:
        return float(value)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != p.shape[:2]:
        raise ValueError(f"mask has shape {mask.shape}, expected {p.shape[:2]}")
    if smap.ndim == 3:
        smap = smap.mean(axis=-1)
    pad = (win - 1) // 2
    inner = mask[pad:mask.shape[0] - pad, pad:mask.shape[1] - pad]
    if not inner.any():
        return math.nan
    return float(smap[pad:smap.shape[0] - pad, pad:smap.shape[1] - pad][inner].mean())


def psnr_masked(pred, target, mask) -> float:
    """PSNR over the pixels where ``mask`` (H, W) is true; NaN when the mask is empty."""
    p, t = _check_pair(pred, target)
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != p.shape[:2]:
        raise ValueError(f"mask has shape {mask.shape}, expected {p.shape[:2]}")
    if not mask.any():
        return math.nan
    return mse_to_psnr(float(np.mean((p[mask] - t[mask]) ** 2)))

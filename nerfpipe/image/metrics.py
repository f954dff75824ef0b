"""Image metrics on [0, 1] data: PSNR (peak 1), the report's PSNR convention (peak 255), SSIM, perceptual metrics
that need no downloaded weights, and the registry of metrics (:data:`METRICS`) that configs, verdicts and the
report's tables read. A new metric is one function plus one :class:`Metric` entry (docs/ARCHITECTURE.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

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


# ------------------------------------------------------------------------------------------------- perceptual
# Metrics that need no downloaded weights (LPIPS needs torchvision and backbone weights fetched at run time; neither
# fits here). From torchmetrics: multi-scale SSIM and pixel-domain VIF; and a plain detail ratio written here. Each
# takes float images in [0, 1], (H, W, 3). torchmetrics' spatial correlation coefficient was left out: it scores a
# window without high-frequency content as 0 even when both images agree, so a perfect render on a white
# background scores well below 1.
# Three scales (the first three of Wang et al.'s five weights, renormalised): torchmetrics' five-scale MS-SSIM with an
# 11-pixel window needs images of at least 176 px; three scales need 44, which fits the 100 px default and crops.
MSSSIM_BETAS = tuple(b / sum((0.0448, 0.2856, 0.3001)) for b in (0.0448, 0.2856, 0.3001))
MSSSIM_MIN_SIZE = 44
VIF_MIN_SIZE = 41


def _nchw(name: str, x) -> torch.Tensor:
    a = _as_numpy(name, x)
    if a.ndim != 3 or a.shape[-1] != 3:
        raise ValueError(f"{name}: expected an (H, W, 3) image, got shape {a.shape}")
    return torch.from_numpy(a).permute(2, 0, 1)[None].double()


def _min_size(name: str, pred, minimum: int) -> None:
    h, w = np.shape(pred)[:2]
    if min(h, w) < minimum:
        raise ValueError(f"{name} needs images of at least {minimum}x{minimum} pixels, got {h}x{w} "
                         f"(evaluate a larger crop, or leave {name} out of the perceptual list)")


def msssim(pred, target) -> float:
    """Multi-scale SSIM (Wang et al. 2003) over 3 scales, 11-px Gaussian window (sigma 1.5), data range 1; 1 is
    perfect. Negative contrast terms are clamped at 0 (torchmetrics' ``normalize="relu"``) so the powers are real."""
    _min_size("msssim", pred, MSSSIM_MIN_SIZE)
    from torchmetrics.functional.image import multiscale_structural_similarity_index_measure as ms_ssim
    p, t = _nchw("pred", pred), _nchw("target", target)
    return float(ms_ssim(p, t, data_range=1.0, betas=MSSSIM_BETAS, normalize="relu"))


def vif(pred, target) -> float:
    """Pixel-domain visual information fidelity (Sheikh and Bovik 2006) on 8-bit-scaled images (its noise variance
    2.0 is in grey levels); 1 for identical images, lower for loss of information."""
    _min_size("vif", pred, VIF_MIN_SIZE)
    from torchmetrics.functional.image import visual_information_fidelity
    return float(visual_information_fidelity(_nchw("pred", pred) * 255.0, _nchw("target", target) * 255.0))


_LAPLACIAN = np.array([[0.0, 1.0, 0.0], [1.0, -4.0, 1.0], [0.0, 1.0, 0.0]])


def _laplacian(gray: np.ndarray) -> np.ndarray:
    """4-neighbour Laplacian of the interior pixels (H-2, W-2)."""
    return (gray[:-2, 1:-1] + gray[2:, 1:-1] + gray[1:-1, :-2] + gray[1:-1, 2:] - 4.0 * gray[1:-1, 1:-1])


def detail(pred, target, mask=None) -> float:
    """High-frequency energy of the render over that of the ground truth: sum of the squared Laplacian of the grey
    image, over all interior pixels or those where ``mask``. 1 is as detailed as the truth, below 1 blurrier, above
    1 noisier; NaN where the truth has no detail there."""
    p, t = _check_pair(pred, target)
    gray = (lambda a: a.mean(axis=-1)) if p.ndim == 3 else (lambda a: a)
    lp, lt = _laplacian(gray(p)) ** 2, _laplacian(gray(t)) ** 2
    if mask is not None:
        m = np.asarray(mask, bool)[1:-1, 1:-1]
        lp, lt = lp[m], lt[m]
    denom = float(lt.sum())
    return float(lp.sum()) / denom if denom > 0 else math.nan


@dataclass(frozen=True)
class Metric:
    """One image metric: ``score(pred, target)`` (higher is better), the smallest difference a verdict calls a
    difference (``floor``), the decimals tables show, its unit, the smallest image side it accepts, and whether it
    is a perceptual metric a stage scores on request (its params' ``perceptual`` lists)."""
    name: str
    score: Callable[..., float]
    floor: float
    digits: int
    min_size: int
    perceptual: bool
    unit: str = ""
    label: str = ""         # in prose ("MS-SSIM"); the name where empty

    def __post_init__(self):
        if not self.label:
            object.__setattr__(self, "label", self.name)


METRICS: dict[str, Metric] = {m.name: m for m in (
    Metric("psnr", psnr, floor=0.1, digits=2, min_size=1, perceptual=False, unit="dB", label="PSNR"),
    Metric("ssim", ssim, floor=0.002, digits=4, min_size=7, perceptual=False, label="SSIM"),
    Metric("msssim", msssim, floor=0.002, digits=4, min_size=MSSSIM_MIN_SIZE, perceptual=True, label="MS-SSIM"),
    Metric("vif", vif, floor=0.005, digits=4, min_size=VIF_MIN_SIZE, perceptual=True, label="VIF"),
    Metric("detail", detail, floor=0.02, digits=3, min_size=3, perceptual=True, label="detail ratio"),
)}
def perceptual_names() -> tuple[str, ...]:
    """The perceptual metrics of the registry (read when called, so an entry added later counts)."""
    return tuple(name for name, m in METRICS.items() if m.perceptual)


PERCEPTUAL = perceptual_names()           # as registered by this module (default arguments, tests)
PERCEPTUAL_FUNCTIONS = {name: METRICS[name].score for name in PERCEPTUAL}


def metric_of(key: str) -> Metric:
    """The metric behind a result key: ``psnr_moving``, ``ssim_static``, ``detail_moving``, ``psnr_min_view``..."""
    base = key.removesuffix("_moving").removesuffix("_static")
    if base in METRICS:
        return METRICS[base]
    for name, m in METRICS.items():
        if base.startswith(name + "_"):
            return m
    raise KeyError(f"{key!r} is no metric of the registry; known: {', '.join(METRICS)}")


def moving_crop(mask: np.ndarray | None, height: int, width: int, side: int) -> tuple[int, int, int, int]:
    """(top, left, bottom, right) of a ``side`` square centred on the mask's bounding box (on the frame's centre
    if the mask is empty or absent), kept inside the frame."""
    side = min(side, height, width)
    if mask is not None and np.asarray(mask).any():
        rows, cols = np.nonzero(mask)
        cy, cx = (rows.min() + rows.max()) / 2, (cols.min() + cols.max()) / 2
    else:
        cy, cx = height / 2, width / 2
    top = int(np.clip(round(cy - side / 2), 0, height - side))
    left = int(np.clip(round(cx - side / 2), 0, width - side))
    return top, left, top + side, left + side


def perceptual(pred, target, names=PERCEPTUAL, *, mask=None, crop: tuple[int, int, int, int] | None = None) -> dict:
    """The metrics ``names`` on the whole image and, with ``mask`` (the moving pixels) and ``crop`` (top, left,
    bottom, right around them), ``<name>_moving``: window-based metrics on the crop, ``detail`` on the mask."""
    unknown = [n for n in names if n not in perceptual_names()]
    if unknown:
        raise ValueError(f"unknown perceptual metrics {unknown}; allowed: {', '.join(perceptual_names())}")
    out = {n: METRICS[n].score(pred, target) for n in names}
    if mask is not None and crop is not None and np.asarray(mask).any():
        top, left, bottom, right = crop
        p, t = np.asarray(pred)[top:bottom, left:right], np.asarray(target)[top:bottom, left:right]
        for n in names:
            out[f"{n}_moving"] = detail(pred, target, mask) if n == "detail" else METRICS[n].score(p, t)
    return out

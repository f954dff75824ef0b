"""Weight maps that guide which training pixels fine-tuning draws (report Secs. 5-6).

- MSE-patch map (Sec. 5): the pretrained model's squared error per training pixel, averaged over ``patch`` x
  ``patch`` blocks of each frame (edge blocks of a frame whose size is not a multiple of the patch are kept,
  smaller), raised to ``exponent``; a block N times worse is drawn N^exponent times as often.
- Delta map (Sec. 6): for every training pixel, the sum over ``n`` equally spaced points of its ray of the L1 norm
  of the D-NeRF deformation dx at the frame's time; a threshold on it gives the moving-region mask. The deformation
  is unconstrained in empty space, so the plain sum can be large on every ray; weighting each point by its
  volume-rendering weight at that time instead gives the expected |dx| where the ray meets matter.
- Occupancy change (beyond the report): |dx| is small wherever the part's pose is close to the canonical one (a
  canonical frame in mid-motion leaves the part unmarked mid-sequence). Whether the matter a ray meets at its frame's
  time is there at other times does not depend on the canonical pose: mean_s |alpha(x, s) - alpha(x, t)| over times
  s spanning [0, 1], render-weighted at t, is zero on a static surface and large where the part is elsewhere at
  other times (alpha = 1 - exp(-sigma spacing); for a D-NeRF sigma(x, s) is its canonical density at x + dx(x, s)).
- Colour variance (beyond the report): the variance over times of a pretrained model's colour along each training
  ray: where something moves through a ray its colour changes (any dynamic model, T-NeRF too).
- Mask variants (:data:`MASK_VARIANTS`): which map, and which threshold rule turns it into the mask: over every
  frame (the report), or over the frames after t = 0 only (D-NeRF's dx is 0 at t = 0 by construction, so a
  threshold over all frames can split frame 0 from the rest), optionally with each frame's map divided by its own
  maximum; optionally only over the rays that hit matter (opacity above :data:`HIT_OPACITY`), each frame's median
  over them first subtracted (the frame's static surface sets the floor).

Arrays are per training pixel in the RayBank's frame-major order (frame, row, column), flattened.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np
import torch

from nerfpipe.config.finetune import MaskVariant
from nerfpipe.data.loader import SceneData
from nerfpipe.nerf.cameras import frame_rays
from nerfpipe.nerf.render import compute_weights, ray_aabb

THRESHOLD_METHODS = ("otsu", "quantile", "absolute")
HIT_OPACITY = 0.5       # a ray "hits matter" where more than half its light comes from the scene, not the background


def variant_mask(values: np.ndarray, times: np.ndarray, variant: MaskVariant, method: str, value: float,
                 opacity: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """The mask (N, P) bool of a per-frame map ``values`` (N, P) and the threshold used, by the variant's rule.

    ``opacity`` (N, P), each ray's accumulated render weight, is needed by a ``hits_only`` variant: its map is
    divided by it (the expected value where the ray meets matter) and only the rays above :data:`HIT_OPACITY`
    are thresholded and can be marked."""
    values = np.asarray(values, dtype=np.float64)
    usable = np.ones(values.shape, dtype=bool)
    if variant.after_t0:
        usable[np.asarray(times) <= 0] = False
    if variant.hits_only:
        if opacity is None or np.shape(opacity) != values.shape:
            raise ValueError(f"a hits-only mask needs the rays' opacity of shape {values.shape}, got "
                             f"{None if opacity is None else np.shape(opacity)}")
        opacity = np.asarray(opacity, dtype=np.float64)
        hits = opacity > HIT_OPACITY
        values = np.divide(values, opacity, out=np.zeros_like(values), where=hits)
        usable &= hits
    if variant.per_frame:
        peak = values.max(axis=1, keepdims=True)
        values = np.divide(values, peak, out=np.zeros_like(values), where=peak > 0)
    if variant.frame_floor:
        floor = np.array([np.median(v[u]) if u.any() else 0.0 for v, u in zip(values, usable)])
        values = np.maximum(values - floor[:, None], 0.0)      # below the floor is static too: one class
    pool = values[usable]
    level = threshold_value(pool if pool.size else values.reshape(-1), method, value)
    return (values > level) & usable, level


def occupancy_change(density: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], times: np.ndarray,
                     spacing: float) -> Callable[[torch.Tensor, torch.Tensor], torch.Tensor]:
    """The point value ``(x (M, 3), t (M, 1)) -> (M,)`` for :func:`ray_map`: the mean over ``times`` s of
    |alpha(x, s) - alpha(x, t)|, alpha = 1 - exp(-density(x, .) spacing) (each point's opacity over ``spacing``)."""
    if len(times) < 2:
        raise ValueError(f"the occupancy change needs at least 2 times, got {len(times)}")
    if not spacing > 0:
        raise ValueError(f"the occupancy change needs a spacing > 0, got {spacing}")

    def alpha(x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        return 1.0 - torch.exp(-density(x, t).float() * spacing)

    def change(x: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        now = alpha(x, t)
        return sum((alpha(x, torch.full_like(t, float(s))) - now).abs() for s in times) / len(times)
    return change


def expand_blocks(values: np.ndarray, factor: int) -> np.ndarray:
    """``values`` (..., h, w) with each value repeated over a ``factor`` x ``factor`` block: (..., h*factor, w*factor).
    A map computed on frames loaded at 1/factor of the width stands for the pixels each of its rays covers."""
    if factor < 1:
        raise ValueError(f"factor must be >= 1, got {factor}")
    return np.repeat(np.repeat(values, factor, axis=-2), factor, axis=-1)


def block_mean(values: np.ndarray, patch: int) -> np.ndarray:
    """Each pixel of ``values`` (..., H, W) replaced by the mean of its ``patch`` x ``patch`` block; blocks start at
    the top-left corner and the last row / column of blocks may be smaller (kept, not cropped)."""
    if patch < 1:
        raise ValueError(f"patch must be >= 1, got {patch}")
    *lead, h, w = values.shape
    nh, nw = math.ceil(h / patch), math.ceil(w / patch)
    padded = np.zeros((*lead, nh * patch, nw * patch), dtype=np.float64)
    counts = np.zeros((nh * patch, nw * patch), dtype=np.float64)
    padded[..., :h, :w] = values
    counts[:h, :w] = 1.0
    sums = padded.reshape(*lead, nh, patch, nw, patch).sum(axis=(-3, -1))
    n = counts.reshape(nh, patch, nw, patch).sum(axis=(-3, -1))
    means = sums / n
    return expand_blocks(means, patch)[..., :h, :w]


def mse_weights(renders: np.ndarray, targets: np.ndarray, patch: int, exponent: float) -> tuple[np.ndarray, dict]:
    """Per-pixel weights (N*H*W,) float64 summing to 1 (or all zero when the model is perfect), and stats.

    ``renders``, ``targets``: (N, H, W, 3). The squared error is averaged over colour channels, then over blocks."""
    if renders.shape != targets.shape:
        raise ValueError(f"renders {renders.shape} and targets {targets.shape} differ in shape")
    if not (math.isfinite(exponent) and exponent >= 0):
        raise ValueError(f"exponent must be finite and >= 0, got {exponent}")
    err = ((renders.astype(np.float64) - targets.astype(np.float64)) ** 2).mean(axis=-1)     # (N, H, W)
    blocks = block_mean(err, patch)
    weights = np.power(blocks, exponent)          # exponent 0: every pixel alike (uniform); 1: proportional to MSE
    total = weights.sum()
    flat = (weights / total).reshape(-1) if total > 0 else weights.reshape(-1)
    top = np.sort(flat)[::-1]
    stats = {"pixels": int(flat.size), "mean_mse": float(err.mean()), "max_block_mse": float(blocks.max()),
             "min_block_mse": float(blocks.min()),
             "mass_in_top_10pct": float(top[: max(flat.size // 10, 1)].sum()) if total > 0 else math.nan,
             "effective_fraction": float(1.0 / (flat.size * np.square(flat).sum())) if total > 0 else math.nan}
    return flat, stats


def delta_map(deformation: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], data: SceneData, n_samples: int,
              device: torch.device, *, bound: float | None = None, chunk: int = 4096,
              density: Callable[[torch.Tensor, torch.Tensor], torch.Tensor] | None = None) -> np.ndarray:
    """(N*H*W,) sum over ``n_samples`` equally spaced points of each training ray of ``|dx|_1`` at its frame's time,
    ``deformation(x (M, 3), t (M, 1)) -> dx (M, 3)``; render-weighted with ``density`` (:func:`ray_map`)."""
    return ray_map(lambda x, t: deformation(x, t).float().abs().sum(dim=-1), data, n_samples, device, bound=bound,
                   chunk=chunk, density=density)


def occupancy_maps(density: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], data: SceneData, n_samples: int,
                   device: torch.device, *, times: np.ndarray, spacing: float, bound: float | None = None,
                   chunk: int = 4096) -> dict[str, np.ndarray]:
    """Two (N*H*W,) maps from one pass of :func:`ray_map` with ``density``'s render weights: ``occupancy``, the
    render-weighted :func:`occupancy_change` over ``times``, and ``opacity``, each ray's accumulated render weight
    (1 where it meets opaque matter, 0 where it sees the background)."""
    change = occupancy_change(density, times, spacing)
    both = ray_map(lambda x, t: torch.stack([change(x, t), torch.ones(x.shape[0], device=x.device)], dim=-1),
                   data, n_samples, device, bound=bound, chunk=chunk, density=density)
    return {"occupancy": both[:, 0], "opacity": both[:, 1]}


@torch.no_grad()
def ray_map(point_value: Callable[[torch.Tensor, torch.Tensor], torch.Tensor], data: SceneData, n_samples: int,
            device: torch.device, *, bound: float | None = None, chunk: int = 4096,
            density: Callable[[torch.Tensor, torch.Tensor], torch.Tensor] | None = None) -> np.ndarray:
    """(N*H*W,) sum over ``n_samples`` equally spaced points of each training ray of ``point_value(x (M, 3),
    t (M, 1)) -> (M,)`` at its frame's time ((N*H*W, K) for a point value (M, K)).

    The points are the midpoints of ``n_samples`` equal bins of [near, far], or of the ray's chord through the box
    [-bound, bound]^3 when ``bound`` is given (the scene box of an occupancy-grid model; a ray that misses the box
    sums to 0). With ``density(x, t) -> sigma (M,)`` each point counts with its volume-rendering weight along the
    ray (equal bins, finite last bin): the expected value where the ray meets matter, times its opacity."""
    if data.times is None:
        raise ValueError(f"{data.root}: a ray map needs a dynamic scene with per-frame time")
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    rays_o, rays_d = frame_rays(data.poses, data.H, data.W, data.focal, device)
    out = []
    for f in range(len(data)):
        o, d = rays_o[f].reshape(-1, 3), rays_d[f].reshape(-1, 3)
        for start in range(0, o.shape[0], chunk):
            oc, dc = o[start:start + chunk], d[start:start + chunk]
            if bound is None:
                lo = torch.full((oc.shape[0],), data.near, device=device)
                hi = torch.full((oc.shape[0],), data.far, device=device)
                hit = torch.ones(oc.shape[0], dtype=torch.bool, device=device)
            else:
                t_in, t_out, hit = ray_aabb(oc, dc, bound)
                lo = torch.maximum(t_in, torch.full_like(t_in, data.near))
                hi = torch.minimum(t_out, torch.full_like(t_out, data.far))
                hit = hit & (hi > lo)
            frac = (torch.arange(n_samples, device=device, dtype=torch.float32) + 0.5) / n_samples
            t = lo[:, None] + (hi - lo)[:, None] * frac                            # (R, S) midpoints
            x = oc[:, None, :] + t[..., None] * dc[:, None, :]
            times = torch.full((x.shape[0] * n_samples, 1), float(data.times[f]), device=device)
            value = point_value(x.reshape(-1, 3), times).float()
            columns = value.ndim == 2
            per_point = value.reshape(x.shape[0], n_samples, -1)                         # (R, S, K)
            if density is not None:
                sigma = density(x.reshape(-1, 3), times).float().reshape(x.shape[0], n_samples)
                weights = compute_weights(sigma, t, dc, deltas=((hi - lo) / n_samples)[:, None])
                per_point = per_point * weights[..., None]
            total = per_point.sum(dim=1)                                                 # (R, K)
            out.append(torch.where(hit[:, None], total, torch.zeros_like(total)).cpu())
    values = torch.cat(out).numpy().astype(np.float64)
    return values if columns else values[:, 0]


@torch.no_grad()
def colour_maps(render: Callable[[torch.Tensor, torch.Tensor, float], torch.Tensor], data: SceneData,
                times: np.ndarray, device: torch.device, *, chunk: int = 4096) -> dict[str, np.ndarray]:
    """Two (N*H*W,) maps from the colour ``render(rays_o (R, 3), rays_d (R, 3), t) -> rgb (R, 3)`` gives along each
    training ray at every one of ``times``: ``colour``, the variance over the times (mean over the channels), large
    where something moves through the ray at some time; ``colour_deviation``, the distance of the ray's training
    colour from the median of those renders, large where something other than the ray's usual content is in it at
    the frame's own time (the moving part covers a pixel for less than half the sequence)."""
    if len(times) < 2:
        raise ValueError(f"the colour maps need at least 2 times, got {len(times)}")
    rays_o, rays_d = frame_rays(data.poses, data.H, data.W, data.focal, device)
    variance, deviation = [], []
    for f in range(len(data)):
        o, d = rays_o[f].reshape(-1, 3), rays_d[f].reshape(-1, 3)
        seen = torch.from_numpy(np.ascontiguousarray(data.images[f], dtype=np.float32)).reshape(-1, 3)
        for start in range(0, o.shape[0], chunk):
            oc, dc = o[start:start + chunk], d[start:start + chunk]
            rgb = torch.stack([render(oc, dc, float(t)).float() for t in times]).cpu()      # (K, R, 3)
            variance.append(rgb.var(dim=0, unbiased=False).mean(dim=-1))
            deviation.append((seen[start:start + chunk] - rgb.median(dim=0).values).norm(dim=-1))
    return {"colour": torch.cat(variance).numpy().astype(np.float64),
            "colour_deviation": torch.cat(deviation).numpy().astype(np.float64)}


def otsu_threshold(values: np.ndarray) -> float:
    """Otsu's threshold computed exactly (no histogram): of every split of the sorted values between two distinct
    values, the one with the largest between-class variance w0 w1 (m0 - m1)^2; the midpoint of that gap. (A
    histogram's threshold is a bin centre, so values in that bin just above it land on the wrong side.)"""
    v = np.sort(np.asarray(values, dtype=np.float64).reshape(-1))
    if v.size == 0:
        return math.inf
    if v[0] == v[-1]:
        return float(v[-1])                                   # one value: nothing is above it
    cut = np.nonzero(np.diff(v) > 0)[0]                       # split after index k: v[:k+1] | v[k+1:]
    n = v.size
    below = np.cumsum(v)[cut]
    w0 = (cut + 1) / n
    m0 = below / (cut + 1)
    m1 = (v.sum() - below) / (n - cut - 1)
    k = cut[int(np.argmax(w0 * (1 - w0) * (m0 - m1) ** 2))]
    return float((v[k] + v[k + 1]) / 2)


def threshold_value(values: np.ndarray, method: str, value: float) -> float:
    """The mask threshold: Otsu's on ``values``; their ``value`` quantile (0 < value < 1); or ``value`` itself."""
    if method == "otsu":
        return otsu_threshold(np.asarray(values)[np.isfinite(values)])
    if method == "quantile":
        if not 0 < value < 1:
            raise ValueError(f"a quantile threshold must lie in (0, 1), got {value}")
        return float(np.quantile(values, value))
    if method == "absolute":
        if not value >= 0:
            raise ValueError(f"an absolute threshold must be >= 0, got {value}")
        return float(value)
    raise ValueError(f"unknown threshold method {method!r}; allowed: {', '.join(THRESHOLD_METHODS)}")


def mask_scores(mask: np.ndarray, truth: np.ndarray) -> dict:
    """IoU, precision and recall of a predicted moving-region mask against the ground truth (both bool)."""
    mask, truth = np.asarray(mask, bool).reshape(-1), np.asarray(truth, bool).reshape(-1)
    tp = float(np.sum(mask & truth))
    fp, fn = float(np.sum(mask & ~truth)), float(np.sum(~mask & truth))
    return {"iou": tp / (tp + fp + fn) if tp + fp + fn else math.nan,
            "precision": tp / (tp + fp) if tp + fp else math.nan,
            "recall": tp / (tp + fn) if tp + fn else math.nan,
            "mask_fraction": float(mask.mean()), "truth_fraction": float(truth.mean())}

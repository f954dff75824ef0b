"""Render rays through a coarse (and optional fine) field: sample, query, composite. Device-agnostic."""
from __future__ import annotations

from typing import Protocol

import torch

from nerfpipe.core.profiling import phase
from nerfpipe.core.runtime import autocast
from nerfpipe.nerf.checks import check_tensor
from nerfpipe.nerf.render.batching import query_field, query_rows
from nerfpipe.nerf.render.occupancy import OccupancyGrid, occupancy_samples
from nerfpipe.nerf.render.point_sampling import hierarchical_samples, stratified_samples
from nerfpipe.nerf.render.volume import compute_weights, volume_render

# Early ray termination without autograd: a sample whose render weight is below this gets no colour query (its
# colour counts as 0). A ray has at most a few hundred samples, so its colour moves by < 1e-4 (-80 dB); the density,
# and so opacity and depth, stay exact.
VISIBLE_WEIGHT = 1e-6


class Field(Protocol):
    """What the renderer needs from a network (see ``nerfpipe.nerf.fields``)."""
    uses_directions: bool
    uses_time: bool

    def __call__(self, x: torch.Tensor, d: torch.Tensor | None, t: torch.Tensor | None
                 ) -> tuple[torch.Tensor, torch.Tensor]: ...


def _query(field: Field, t_samples: torch.Tensor, rays_o: torch.Tensor, rays_d: torch.Tensor,
           viewdirs: torch.Tensor, times: torch.Tensor | None, precision: str):
    """Points x = o + t d (R, S, 3) and the field's (rgb (R, S, 3), sigma (R, S)) there, fp32."""
    n_rays, n_samples = t_samples.shape
    points = rays_o[:, None, :] + t_samples[..., None] * rays_d[:, None, :]
    x = points.reshape(-1, 3)
    d = viewdirs[:, None, :].expand(n_rays, n_samples, 3).reshape(-1, 3) if field.uses_directions else None
    tt = times[:, None, :].expand(n_rays, n_samples, 1).reshape(-1, 1) if field.uses_time else None
    # Only the field's MLPs run under autocast; fields encode in fp32 and return fp32, compositing is fp32.
    with autocast(rays_o.device, precision):
        rgb, sigma = query_field(field, x, d, tt, pad=False)
    return points, rgb.float().reshape(n_rays, n_samples, 3), sigma.float().reshape(n_rays, n_samples)


def _pass(field, t_samples, rays_o, rays_d, viewdirs, times, precision, white_background, return_samples):
    points, rgb, sigma = _query(field, t_samples, rays_o, rays_d, viewdirs, times, precision)
    out = volume_render(sigma, rgb, t_samples, rays_d, white_background=white_background)
    if return_samples:
        out.update(t=t_samples, points=points, sigma=sigma, sample_rgb=rgb)
    return out


def _visible_query(field, x, d, tt, kept, t, delta, rays_d, precision, pad: bool
                   ) -> tuple[torch.Tensor, torch.Tensor, int]:
    """Density of every kept sample, colour only of those whose render weight reaches VISIBLE_WEIGHT (early ray
    termination and empty space in one rule): (rgb (M, 3), sigma (M,), colour queries)."""
    n_rays, n_samples = t.shape
    if x.shape[0] == 0:
        return x.new_zeros((0, 3)), x.new_zeros(0), 0
    with autocast(rays_d.device, precision):
        sigma_kept, geometry = query_rows(field.geometry, x, tt, pad=pad)
    sigma = t.new_zeros(n_rays * n_samples).index_copy(0, kept, sigma_kept.float()).reshape(n_rays, n_samples)
    weights = compute_weights(sigma, t, rays_d, delta).reshape(-1).index_select(0, kept)
    visible = torch.nonzero(weights >= VISIBLE_WEIGHT).squeeze(1)
    rgb = sigma_kept.new_zeros((kept.shape[0], 3))
    if visible.numel():
        with autocast(rays_d.device, precision):
            (colour,) = query_rows(lambda g, d_: (field.colour(g, d_),), geometry.index_select(0, visible),
                                   None if d is None else d.index_select(0, visible), pad=pad)
        rgb = rgb.index_copy(0, visible, colour.float())
    return rgb, sigma_kept, int(visible.numel())


def _grid_pass(field, grid: OccupancyGrid, rays_o, rays_d, viewdirs, times, near, far, n_samples, perturb,
               generator, precision, white_background, return_samples, pad_batches, early_stop=False):
    """One pass over the occupied samples only: the field sees (M, 3) points, M = number of kept samples.
    ``early_stop`` (no autograd, a field with ``geometry`` / ``colour``): colour only where it is visible."""
    with phase("occupancy_samples"):
        t, delta, keep = occupancy_samples(rays_o, rays_d, near, far, grid, n_samples, perturb=perturb,
                                           generator=generator)
        n_rays = t.shape[0]
        # The kept samples by flat index (ray-major): index_select and index_copy move just those rows, where a
        # boolean mask over (R, S, 3) would pass over every sample (the same numbers, half the compositing time).
        kept = torch.nonzero(keep.reshape(-1)).squeeze(1)
        ray = torch.div(kept, n_samples, rounding_mode="floor")
        x = rays_o.index_select(0, ray) + t.reshape(-1).index_select(0, kept)[:, None] * rays_d.index_select(0, ray)
        d = viewdirs.index_select(0, ray) if field.uses_directions else None
        tt = times.index_select(0, ray) if field.uses_time else None
    if early_stop and not torch.is_grad_enabled() and hasattr(field, "geometry"):
        rgb_kept, sigma_kept, _ = _visible_query(field, x, d, tt, kept, t, delta, rays_d, precision, pad_batches)
    else:
        with autocast(rays_o.device, precision):
            rgb_kept, sigma_kept = query_field(field, x, d, tt, pad=pad_batches)   # M == 0 too: the loss stays
    with phase("composite"):
        sigma = t.new_zeros(n_rays * n_samples).index_copy(0, kept, sigma_kept.float()).reshape(n_rays, n_samples)
        rgb = t.new_zeros((n_rays * n_samples, 3)).index_copy(0, kept, rgb_kept.float()).reshape(n_rays, n_samples, 3)
        out = volume_render(sigma, rgb, t, rays_d, white_background=white_background, deltas=delta)
    out["samples_per_ray"] = keep.sum(dim=-1)
    if return_samples:
        points = rays_o[:, None, :] + t[..., None] * rays_d[:, None, :]
        out.update(t=t, points=points, sigma=sigma, sample_rgb=rgb, keep=keep)
    return out


def render_rays(rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, coarse: Field, fine: Field | None = None,
                times: torch.Tensor | None = None, n_coarse: int = 64, n_fine: int = 0, perturb: bool = True,
                white_background: bool = True, precision: str = "fp32", generator: torch.Generator | None = None,
                return_samples: bool = False, grid: OccupancyGrid | None = None, bins: str = "equal",
                pad_batches: bool = True, early_stop: bool = False) -> dict[str, dict[str, torch.Tensor] | None]:
    """Render rays ``rays_o``, ``rays_d`` (R, 3) (``rays_d`` unnormalised, as from the camera) between near and far.

    ``times`` (R, 1) are per-ray times for fields with ``uses_time``. ``n_fine > 0`` adds NeRF's hierarchical pass
    through ``fine`` (the coarse field when ``fine`` is None, as nerf-pytorch does), evaluated at the sorted union of
    coarse and fine t. ``perturb`` jitters the stratified samples and draws random (not linspace) importance samples.
    ``precision`` "bf16" runs the field MLPs under autocast; encodings and compositing stay fp32. ``bins``: the
    stratified convention of the coarse samples ("equal" bins, or nerf-pytorch's "linspace"; see
    :func:`stratified_samples`).
    ``grid``: an occupancy grid; then the n_coarse stratified samples span the ray's chord through the grid's box,
    only occupied ones are evaluated, and there is no fine pass (n_fine must be 0). That pass adds
    ``samples_per_ray`` (R,), the evaluated samples; ``pad_batches`` pads its query to a few fixed sizes
    (:mod:`.batching`); ``early_stop`` (without autograd) queries the colour only of samples whose render weight
    reaches :data:`VISIBLE_WEIGHT`.

    Returns ``{"coarse": {...}, "fine": {...} | None}``; each pass holds rgb (R, 3), depth (R,), acc (R,),
    weights (R, S) and, with ``return_samples``, t (R, S), points (R, S, 3), sigma (R, S), sample_rgb (R, S, 3).
    """
    check_tensor("rays_o", rays_o, ndim=2, last_dim=3)
    check_tensor("rays_d", rays_d, ndim=2, last_dim=3)
    if rays_o.shape != rays_d.shape:
        raise ValueError(f"rays_o has shape {tuple(rays_o.shape)} but rays_d has shape {tuple(rays_d.shape)}")
    if n_fine < 0:
        raise ValueError(f"n_fine must be >= 0, got {n_fine}")
    fine_field = fine if fine is not None else coarse
    needs_time = coarse.uses_time or (n_fine > 0 and fine_field.uses_time)
    if needs_time:
        if times is None:
            raise ValueError("the field uses time (uses_time=True) but render_rays got times=None; pass times (R, 1)")
        check_tensor("times", times, ndim=2, last_dim=1)
        if times.shape[0] != rays_o.shape[0]:
            raise ValueError(f"times has shape {tuple(times.shape)} but there are {rays_o.shape[0]} rays")
        times = times.float()
    rays_o, rays_d = rays_o.float(), rays_d.float()
    viewdirs = rays_d / torch.linalg.vector_norm(rays_d, dim=-1, keepdim=True)

    if grid is not None:
        if n_fine > 0 or fine is not None:
            raise ValueError(f"the occupancy grid replaces the hierarchical pass: expected n_fine=0 and fine=None, "
                             f"got n_fine={n_fine}" + (" and a fine field" if fine is not None else ""))
        out = _grid_pass(coarse, grid, rays_o, rays_d, viewdirs, times, near, far, n_coarse, perturb, generator,
                         precision, white_background, return_samples, pad_batches, early_stop)
        return {"coarse": out, "fine": None}
    t_coarse = stratified_samples(rays_o, rays_d, near, far, n_coarse, perturb=perturb, generator=generator, bins=bins)
    out_coarse = _pass(coarse, t_coarse, rays_o, rays_d, viewdirs, times, precision, white_background, return_samples)
    out_fine = None
    if n_fine > 0:
        t_all = hierarchical_samples(t_coarse, out_coarse["weights"], n_fine, deterministic=not perturb,
                                     generator=generator)
        out_fine = _pass(fine_field, t_all, rays_o, rays_d, viewdirs, times, precision, white_background,
                         return_samples)
    return {"coarse": out_coarse, "fine": out_fine}


@torch.no_grad()
def render_image(rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, coarse: Field, fine: Field | None = None,
                 times: torch.Tensor | float | None = None, n_coarse: int = 64, n_fine: int = 0,
                 perturb: bool = False, white_background: bool = True, precision: str = "fp32",
                 chunk: int = 4096, generator: torch.Generator | None = None, grid: OccupancyGrid | None = None,
                 bins: str = "equal", pad_batches: bool = True, early_stop: bool = False) -> dict[str, torch.Tensor]:
    """Render an image of rays (H, W, 3) in chunks of ``chunk`` rays without autograd (memory bounded by chunk).

    ``times`` is a float (one time for the whole image) or (H, W, 1); ``early_stop``: see :func:`render_rays`.
    Returns the last pass (fine when n_fine > 0)
    as rgb (H, W, 3), depth (H, W), acc (H, W), plus rgb_coarse (H, W, 3) when there is a fine pass.
    """
    check_tensor("rays_o", rays_o, ndim=3, last_dim=3)
    check_tensor("rays_d", rays_d, ndim=3, last_dim=3)
    if rays_o.shape != rays_d.shape:
        raise ValueError(f"rays_o has shape {tuple(rays_o.shape)} but rays_d has shape {tuple(rays_d.shape)}")
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    h, w, _ = rays_o.shape
    flat_o, flat_d = rays_o.reshape(-1, 3), rays_d.reshape(-1, 3)
    flat_t = None
    if times is not None:
        if isinstance(times, torch.Tensor):
            check_tensor("times", times, ndim=3, last_dim=1)
            if times.shape[:2] != (h, w):
                raise ValueError(f"times has shape {tuple(times.shape)} but the rays are ({h}, {w}, 3)")
            flat_t = times.reshape(-1, 1).float()
        else:
            flat_t = torch.full((h * w, 1), float(times), device=rays_o.device)
    parts: dict[str, list[torch.Tensor]] = {"rgb": [], "depth": [], "acc": [], "rgb_coarse": []}
    for start in range(0, h * w, chunk):
        sl = slice(start, start + chunk)
        out = render_rays(flat_o[sl], flat_d[sl], near=_chunk(near, sl), far=_chunk(far, sl), coarse=coarse,
                          fine=fine, times=None if flat_t is None else flat_t[sl], n_coarse=n_coarse,
                          n_fine=n_fine, perturb=perturb, white_background=white_background, precision=precision,
                          generator=generator, grid=grid, bins=bins, pad_batches=pad_batches, early_stop=early_stop)
        last = out["fine"] if out["fine"] is not None else out["coarse"]
        for k in ("rgb", "depth", "acc"):
            parts[k].append(last[k])
        if out["fine"] is not None:
            parts["rgb_coarse"].append(out["coarse"]["rgb"])
    result = {"rgb": torch.cat(parts["rgb"]).reshape(h, w, 3), "depth": torch.cat(parts["depth"]).reshape(h, w),
              "acc": torch.cat(parts["acc"]).reshape(h, w)}
    if parts["rgb_coarse"]:
        result["rgb_coarse"] = torch.cat(parts["rgb_coarse"]).reshape(h, w, 3)
    return result


def _chunk(v, sl: slice):
    """near/far per pixel (H, W) or (H, W, 1) are sliced like the flattened rays; scalars pass through."""
    if isinstance(v, torch.Tensor) and v.ndim >= 2:
        return v.reshape(-1, 1)[sl]
    return v

"""Empty-space skipping with an occupancy grid (as Instant-NGP and nerfacc): the scene lives in the box [-b, b]^3,
a G^3 grid keeps a running estimate of the field's density per cell, and only samples in occupied cells are sent
to the network. Everything else about the ray (stratified samples, compositing) is NeRF's.
"""
from __future__ import annotations

from typing import Callable

import torch
from torch import nn

from nerfpipe.nerf.checks import check_tensor
from nerfpipe.nerf.render.batching import query_field
from nerfpipe.nerf.render.point_sampling import ray_bounds, stratified_samples, uniform_like


def ray_aabb(rays_o: torch.Tensor, rays_d: torch.Tensor, bound: float
             ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Slab test of rays (R, 3) against the box [-bound, bound]^3: (t_enter (R,), t_exit (R,), hit (R,) bool).

    t is the ray parameter of ``rays_o + t rays_d`` (``rays_d`` need not be unit); t_enter is clamped at 0 (a ray
    starting inside the box enters at its origin). ``hit`` is False where the ray misses or the box is behind it.
    """
    check_tensor("rays_o", rays_o, ndim=2, last_dim=3)
    check_tensor("rays_d", rays_d, ndim=2, last_dim=3)
    if not bound > 0:
        raise ValueError(f"bound must be > 0, got {bound}")
    o, d = rays_o.float(), rays_d.float()
    tiny = 1e-12
    safe_d = torch.where(d.abs() < tiny, torch.full_like(d, tiny), d)   # axis-parallel rays: slab at +-inf
    t0, t1 = (-bound - o) / safe_d, (bound - o) / safe_d
    t_enter = torch.minimum(t0, t1).amax(dim=-1).clamp(min=0.0)
    t_exit = torch.maximum(t0, t1).amin(dim=-1)
    return t_enter, t_exit, t_exit > t_enter


class OccupancyGrid(nn.Module):
    """A ``resolution``^3 grid over [-bound, bound]^3; ``occupied`` (G, G, G) bool, ``density`` the running max
    estimate (decayed each update) of sigma in each cell. Starts fully occupied. Buffers, so it checkpoints with
    ``state_dict``.

    A cell is occupied when the opacity of crossing it, ``1 - exp(-sigma * cell)``, exceeds
    ``min(threshold, mean opacity)``: the mean cap keeps a grid from emptying while a young field is faint everywhere.
    ``decay`` 0.8 per update (nerfacc: 0.95) lets the short CPU schedules prune early floaters within ~20 updates.
    If every estimate is 0 (a ReLU density dead everywhere) no cell would pass, no sample would reach the network
    again and nothing could re-occupy a cell: the update then keeps the grid full and counts it in ``fallbacks``.
    ``update_fraction`` < 1 re-estimates only that share of the cells (drawn at random) plus every occupied cell
    per update, after ``round(1 / update_fraction)`` updates of all cells (nerfacc does the same with 1/4); the
    other cells only decay.
    """

    def __init__(self, bound: float = 1.5, resolution: int = 64, threshold: float = 0.01, decay: float = 0.8,
                 update_fraction: float = 1.0):
        super().__init__()
        if not bound > 0:
            raise ValueError(f"bound must be > 0, got {bound}")
        if resolution < 2:
            raise ValueError(f"resolution must be >= 2, got {resolution}")
        if not 0 <= threshold < 1:
            raise ValueError(f"threshold must be in [0, 1), got {threshold}")
        if not 0 <= decay <= 1:
            raise ValueError(f"decay must be in [0, 1], got {decay}")
        if not 0 < update_fraction <= 1:
            raise ValueError(f"update_fraction must be in (0, 1], got {update_fraction}")
        self.bound, self.resolution, self.threshold, self.decay = float(bound), int(resolution), threshold, decay
        self.update_fraction = float(update_fraction)
        g = self.resolution
        self.register_buffer("density", torch.zeros(g, g, g))
        self.register_buffer("occupied", torch.ones(g, g, g, dtype=torch.bool))
        self.register_buffer("updates", torch.zeros((), dtype=torch.long))
        self.register_buffer("fallbacks", torch.zeros((), dtype=torch.long))

    @property
    def cell_size(self) -> float:
        return 2.0 * self.bound / self.resolution

    @property
    def occupied_fraction(self) -> float:
        return float(self.occupied.float().mean())

    def cell_index(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Integer cell coordinates (..., 3) int32 of ``points`` (..., 3), clamped, and whether each point is in
        the box (False for NaN)."""
        check_tensor("points", points, last_dim=3)
        p = points.float()
        inside = p.abs().amax(dim=-1) <= self.bound
        # int32 and an in-place clamp: a third of the time of int64 here, for the ~100k samples of a step.
        idx = torch.floor((p + self.bound) / self.cell_size).to(torch.int32).clamp_(0, self.resolution - 1)
        return idx, inside

    def is_occupied(self, points: torch.Tensor) -> torch.Tensor:
        """(...,) bool: the point is inside the box and its cell is occupied."""
        idx, inside = self.cell_index(points)
        g = self.resolution
        flat = (idx[..., 0] * g + idx[..., 1]) * g + idx[..., 2]      # one gather from the flat grid
        return inside & self.occupied.reshape(-1)[flat]

    def cell_centres(self) -> torch.Tensor:
        g = self.resolution
        axis = (torch.arange(g, device=self.density.device, dtype=torch.float32) + 0.5) * self.cell_size - self.bound
        return torch.stack(torch.meshgrid(axis, axis, axis, indexing="ij"), dim=-1)     # (G, G, G, 3)

    @torch.no_grad()
    def update(self, density_fn: Callable[[torch.Tensor], torch.Tensor], generator: torch.Generator | None = None,
               chunk: int = 1 << 16) -> float:
        """Re-estimate cells from ``density_fn(points (N, 3)) -> sigma (N,)`` at one jittered point per cell (all of
        them, or the random share and the occupied ones, see the class); returns the occupied fraction."""
        centres = self.cell_centres().reshape(-1, 3)
        n_cells = centres.shape[0]
        cells = None
        if self.update_fraction < 1 and int(self.updates) >= round(1 / self.update_fraction):
            drawn = torch.randint(n_cells, (int(self.update_fraction * n_cells),), generator=generator,
                                  device=generator.device if generator is not None else centres.device)
            cells = torch.unique(torch.cat([drawn.to(centres.device), torch.nonzero(self.occupied.reshape(-1))[:, 0]]))
            centres = centres[cells]
        jitter = (uniform_like(tuple(centres.shape), centres, generator) - 0.5) * self.cell_size
        points = centres + jitter
        sigma = torch.cat([density_fn(points[i:i + chunk]).float().reshape(-1) for i in range(0, len(points), chunk)])
        if sigma.shape[0] != points.shape[0]:
            raise ValueError(f"density_fn returned {sigma.shape[0]} values for {points.shape[0]} points")
        sigma = torch.nan_to_num(sigma, nan=0.0).clamp(min=0.0)
        decayed = self.density.reshape(-1) * self.decay
        if cells is None:
            decayed = torch.maximum(decayed, sigma)
        else:
            decayed[cells] = torch.maximum(decayed[cells], sigma)
        self.density.copy_(decayed.reshape(self.density.shape))
        opacity = 1.0 - torch.exp(-self.density * self.cell_size)
        level = min(self.threshold, float(opacity.mean()))
        occupied = opacity > level
        if not bool(occupied.any()):
            occupied.fill_(True)
            self.fallbacks += 1
        self.occupied.copy_(occupied)
        self.updates += 1
        return self.occupied_fraction


def occupancy_samples(rays_o: torch.Tensor, rays_d: torch.Tensor, near, far, grid: OccupancyGrid, n_samples: int, *,
                      perturb: bool, generator: torch.Generator | None = None
                      ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Stratified samples over each ray's stretch of [near, far] inside the grid's box, and which are occupied.

    Returns t (R, S) sorted, the bin width delta (R, 1) in ray-parameter units (all S bins of a ray are equal), and
    keep (R, S) bool: inside the box, in an occupied cell, on a ray that meets the box.
    """
    n_rays = rays_o.shape[0]
    t_enter, t_exit, hit = ray_aabb(rays_o, rays_d, grid.bound)
    near_t = ray_bounds("near", near, n_rays, rays_o).squeeze(-1)
    far_t = ray_bounds("far", far, n_rays, rays_o).squeeze(-1)
    lo, hi = torch.maximum(t_enter, near_t), torch.minimum(t_exit, far_t)
    hit = hit & (hi > lo)
    lo = torch.where(hit, lo, near_t)
    hi = torch.where(hit, hi, torch.maximum(far_t, near_t + 1e-6))
    t = stratified_samples(rays_o, rays_d, lo[:, None], hi[:, None], n_samples, perturb=perturb, generator=generator)
    points = rays_o[:, None, :].float() + t[..., None] * rays_d[:, None, :].float()
    keep = grid.is_occupied(points) & hit[:, None]
    delta = ((hi - lo) / n_samples)[:, None]
    return t, delta, keep


def grid_density_fn(field, uses_time: bool, generator: torch.Generator | None = None, *, density_only: bool = True,
                    pad_batches: bool = True) -> Callable[[torch.Tensor], torch.Tensor]:
    """sigma(x) of a field for :meth:`OccupancyGrid.update`. Density does not depend on the view direction (any unit
    vector will do); for dynamic fields each point gets a random time, so over updates the grid covers every time.
    ``density_only``: query the field's ``density`` (trunk and density head only) where it has one, the same sigma
    for about 60 % of a full forward (bench/levers.py measures it off)."""
    def density(x: torch.Tensor) -> torch.Tensor:
        t = uniform_like((x.shape[0], 1), x, generator) if uses_time else None
        if density_only and hasattr(field, "density"):
            return query_field(lambda x_, d_, t_: (None, field.density(x_, t_)), x, None, t, pad=pad_batches)[1]
        d = torch.zeros_like(x)
        d[:, 2] = -1.0
        return query_field(field, x, d if field.uses_directions else None, t, pad=pad_batches)[1]
    return density


__all__ = ["OccupancyGrid", "grid_density_fn", "occupancy_samples", "ray_aabb"]

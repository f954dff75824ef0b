"""Renderer core (report Sec. 3-4): point sampling along rays, the occupancy grid, volume rendering, and ray and
image rendering through fields. Functional, like nerfacc."""
from __future__ import annotations

from nerfpipe.nerf.render.occupancy import OccupancyGrid, grid_density_fn, occupancy_samples, ray_aabb
from nerfpipe.nerf.render.point_sampling import hierarchical_samples, sample_pdf, stratified_samples
from nerfpipe.nerf.render.renderer import Field, render_image, render_rays
from nerfpipe.nerf.render.volume import compute_weights, volume_render

__all__ = ["Field", "OccupancyGrid", "compute_weights", "grid_density_fn", "hierarchical_samples", "occupancy_samples",
           "ray_aabb", "render_image", "render_rays", "sample_pdf", "stratified_samples", "volume_render"]

"""Renderer core (report Sec. 3-4): samplers, volume rendering, ray and image rendering. Functional, like nerfacc."""
from __future__ import annotations

from .rays import Field, render_image, render_rays
from .sampling import hierarchical_samples, sample_pdf, stratified_samples
from .volume import compute_weights, volume_render

__all__ = ["Field", "compute_weights", "hierarchical_samples", "render_image", "render_rays", "sample_pdf",
           "stratified_samples", "volume_render"]

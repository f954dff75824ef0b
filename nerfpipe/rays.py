"""Pinhole rays and projection in the NeRF (nerf-pytorch / Blender, OpenGL) camera convention.

The camera looks down its -z axis with +y up and +x right. Pixel (column i, row j) gets the
direction ``[(i - W/2)/f, -(j - H/2)/f, -1]`` rotated into the world by ``c2w[:3, :3]``; directions
are NOT normalised (so the ray parameter t is depth along the optical axis), exactly as nerf-pytorch.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from nerfpipe.checks import check_tensor


def focal_from_camera_angle(width: int | float, camera_angle_x: float) -> float:
    """Focal length in pixels of an image ``width`` pixels wide with horizontal field of view ``camera_angle_x``."""
    if not (0.0 < camera_angle_x < math.pi):
        raise ValueError(f"camera_angle_x must be in (0, pi), got {camera_angle_x!r}")
    return 0.5 * float(width) / math.tan(0.5 * float(camera_angle_x))


def _check_c2w(c2w: torch.Tensor) -> torch.Tensor:
    check_tensor("c2w", c2w, ndim=2)
    if c2w.shape not in ((3, 4), (4, 4)):
        raise ValueError(f"c2w: expected shape (3, 4) or (4, 4), got {tuple(c2w.shape)}")
    return c2w[:3, :4]


def _check_hw(H: int, W: int, focal: float) -> None:
    if int(H) != H or int(W) != W or H < 1 or W < 1:
        raise ValueError(f"H, W: expected positive integers, got {H!r}, {W!r}")
    if not (float(focal) > 0):
        raise ValueError(f"focal: expected > 0, got {focal!r}")


def get_rays(H: int, W: int, focal: float, c2w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Rays through every pixel: ``rays_o`` and ``rays_d``, both (H, W, 3), in c2w's dtype/device."""
    _check_hw(H, W, focal)
    c2w = _check_c2w(c2w)
    i, j = torch.meshgrid(torch.arange(W, dtype=c2w.dtype, device=c2w.device),
                          torch.arange(H, dtype=c2w.dtype, device=c2w.device), indexing="xy")
    dirs = torch.stack([(i - W * 0.5) / focal, -(j - H * 0.5) / focal, -torch.ones_like(i)], dim=-1)
    rays_d = dirs @ c2w[:3, :3].T
    rays_o = c2w[:3, 3].expand(rays_d.shape)
    return rays_o, rays_d


def get_rays_np(H: int, W: int, focal: float, c2w: np.ndarray, dx: float = 0.0, dy: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """numpy float64 twin of :func:`get_rays`; (dx, dy) shifts the sample inside the pixel (supersampling)."""
    _check_hw(H, W, focal)
    c2w = np.asarray(c2w, dtype=np.float64)
    if c2w.shape not in ((3, 4), (4, 4)):
        raise ValueError(f"c2w: expected shape (3, 4) or (4, 4), got {c2w.shape}")
    i, j = np.meshgrid(np.arange(W, dtype=np.float64) + dx, np.arange(H, dtype=np.float64) + dy, indexing="xy")
    dirs = np.stack([(i - W * 0.5) / focal, -(j - H * 0.5) / focal, -np.ones_like(i)], axis=-1)
    rays_d = dirs @ c2w[:3, :3].T
    rays_o = np.broadcast_to(c2w[:3, 3], rays_d.shape).copy()
    return rays_o, rays_d


def project_points(points: torch.Tensor, H: int, W: int, focal: float, c2w: torch.Tensor,
                   return_depth: bool = False):
    """World points (..., 3) to continuous pixel coordinates (..., 2) as (column, row).

    The inverse of :func:`get_rays`: the ray of pixel (i, j) passes through points projecting to (i, j).
    With ``return_depth`` also returns the depth along the optical axis (> 0 in front of the camera).
    """
    _check_hw(H, W, focal)
    check_tensor("points", points, last_dim=3)
    c2w = _check_c2w(c2w).to(points.dtype)
    p_cam = (points - c2w[:3, 3]) @ c2w[:3, :3]      # R^T (p - t), written row-wise
    depth = -p_cam[..., 2]
    col = focal * p_cam[..., 0] / depth + W * 0.5
    row = -focal * p_cam[..., 1] / depth + H * 0.5
    pix = torch.stack([col, row], dim=-1)
    return (pix, depth) if return_depth else pix

"""Cameras in the NeRF (nerf-pytorch / Blender, OpenGL) convention: pinhole rays, projection and camera poses.

The camera looks down its -z axis with +y up and +x right. Pixel (column i, row j) gets the
direction ``[(i - W/2)/f, -(j - H/2)/f, -1]`` rotated into the world by ``c2w[:3, :3]``; directions
are NOT normalised (so the ray parameter t is depth along the optical axis), exactly as nerf-pytorch.

Poses: Blender-style cameras on a sphere of radius 4 around the origin, looking at it, up = +z world; c2w columns
are the camera's x (right), y (up) and z (backwards) axes and its centre, as nerf_synthetic's ``transform_matrix``.
"""
from __future__ import annotations

import math

import numpy as np
import torch

from nerfpipe.nerf.checks import check_tensor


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


def frame_rays(poses, H: int, W: int, focal: float, device: torch.device | str = "cpu"
               ) -> tuple[torch.Tensor, torch.Tensor]:
    """Rays of every camera in ``poses`` (N, 4, 4): (N, H, W, 3) origins and directions on ``device``."""
    poses = torch.from_numpy(np.asarray(poses, np.float32))
    pairs = [get_rays(H, W, focal, pose) for pose in poses]
    return torch.stack([p[0] for p in pairs]).to(device), torch.stack([p[1] for p in pairs]).to(device)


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


# ------------------------------------------------------------------------------------------------- poses

DEFAULT_RADIUS = 4.0
DEFAULT_CAMERA_ANGLE_X = 0.6911112070083618


def look_at(eye, target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """4x4 c2w of a camera at ``eye`` looking at ``target`` (OpenGL: forward = -z, y up)."""
    eye = np.asarray(eye, dtype=np.float64)
    back = eye - np.asarray(target, dtype=np.float64)
    back /= np.linalg.norm(back)
    right = np.cross(np.asarray(up, dtype=np.float64), back)
    norm = np.linalg.norm(right)
    if norm < 1e-8:
        raise ValueError(f"look_at: view direction {(-back).tolist()} is parallel to up {list(up)}")
    right /= norm
    cam_up = np.cross(back, right)
    c2w = np.eye(4)
    c2w[:3, 0], c2w[:3, 1], c2w[:3, 2], c2w[:3, 3] = right, cam_up, back, eye
    return c2w


def random_hemisphere_poses(n: int, rng: np.random.Generator, radius: float = DEFAULT_RADIUS,
                            min_elevation_deg: float = 5.0, max_elevation_deg: float = 80.0) -> np.ndarray:
    """(n, 4, 4) cameras uniform by area on a band of the upper hemisphere, looking at the origin."""
    z_lo, z_hi = math.sin(math.radians(min_elevation_deg)), math.sin(math.radians(max_elevation_deg))
    z = rng.uniform(z_lo, z_hi, size=n)
    phi = rng.uniform(0, 2 * math.pi, size=n)
    rho = np.sqrt(1 - z * z)
    eyes = radius * np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    return np.stack([look_at(e) for e in eyes]) if n else np.zeros((0, 4, 4))


def circle_poses(n: int, radius: float = DEFAULT_RADIUS, elevation_deg: float = 30.0,
                 phase_deg: float = 0.0) -> np.ndarray:
    """(n, 4, 4) cameras evenly spaced on a circle at ``elevation_deg`` (like the test spiral of lego)."""
    el = math.radians(elevation_deg)
    phis = np.radians(phase_deg) + 2 * math.pi * np.arange(n) / max(n, 1)
    eyes = radius * np.stack([math.cos(el) * np.cos(phis), math.cos(el) * np.sin(phis),
                              np.full(n, math.sin(el))], axis=1)
    return np.stack([look_at(e) for e in eyes]) if n else np.zeros((0, 4, 4))

"""Blender-style cameras: on a sphere of radius 4 around the origin, looking at it, up = +z world.

c2w columns are the camera's x (right), y (up) and z (backwards: the camera looks down -z) axes and
its centre, as in nerf_synthetic's ``transform_matrix``.
"""
from __future__ import annotations

import math

import numpy as np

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

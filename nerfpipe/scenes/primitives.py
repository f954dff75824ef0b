"""Exact ray-primitive intersections in a primitive's local frame, vectorised over N rays.

Each function takes local ray origins ``o`` and (unnormalised) directions ``d`` (N, 3) and returns
``t`` (N,) with ``inf`` for a miss, the outward local normal (N, 3) and surface coordinates ``uv`` (N, 2)
in scene units (for textures). Only hits with ``t > EPS`` count.

Local frames: sphere centred at 0; box centred at 0 with half extents ``half``; cylinder of radius ``r``
along local z from -h to +h, capped; disc in the plane z = 0 with radius ``r``, facing +z.
uv conventions: sphere (longitude * r, latitude * r), box face the two in-face coordinates in axis order
(top/bottom face: (x, y)), cylinder side (angle * r, z), cylinder caps and disc (x, y).
"""
from __future__ import annotations

import numpy as np

EPS = 1e-6


def _safe_inv(d: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):
        return np.where(d == 0.0, np.inf, 1.0 / np.where(d == 0.0, 1.0, d))


def intersect_sphere(o: np.ndarray, d: np.ndarray, r: float):
    a = np.einsum("ij,ij->i", d, d)
    b = 2.0 * np.einsum("ij,ij->i", o, d)
    c = np.einsum("ij,ij->i", o, o) - r * r
    disc = b * b - 4 * a * c
    hit = disc >= 0
    sq = np.sqrt(np.where(hit, disc, 0.0))
    t0, t1 = (-b - sq) / (2 * a), (-b + sq) / (2 * a)
    t = np.where(t0 > EPS, t0, t1)
    t = np.where(hit & (t > EPS), t, np.inf)
    p = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    n = p / r
    lon = np.arctan2(n[:, 1], n[:, 0])
    lat = np.arccos(np.clip(n[:, 2], -1, 1))
    return t, n, np.stack([lon * r, lat * r], axis=1)


def intersect_box(o: np.ndarray, d: np.ndarray, half: np.ndarray):
    half = np.asarray(half, dtype=np.float64)
    inv = _safe_inv(d)
    with np.errstate(invalid="ignore"):
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    # a ray parallel to a slab: inside -> (-inf, inf), outside -> miss
    par = ~np.isfinite(inv)
    inside = np.abs(o) <= half
    t_near = np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_far = np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    axis = np.argmax(t_near, axis=1)
    tmin = t_near.max(axis=1)
    tmax = t_far.min(axis=1)
    hit = (tmax >= tmin) & (tmin > EPS)
    t = np.where(hit, tmin, np.inf)
    rows = np.arange(o.shape[0])
    n = np.zeros_like(o)
    n[rows, axis] = -np.sign(d[rows, axis])
    p = o + np.where(hit, t, 0.0)[:, None] * d
    # in-face coordinates: the two axes other than the face normal, in axis order
    other = np.array([[1, 2], [0, 2], [0, 1]])[axis]
    uv = np.stack([p[rows, other[:, 0]], p[rows, other[:, 1]]], axis=1)
    return t, n, uv


def intersect_cylinder(o: np.ndarray, d: np.ndarray, r: float, h: float):
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2 * (o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1])
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    disc = b * b - 4 * a * c
    ok = (disc >= 0) & (a > 0)
    sq = np.sqrt(np.where(ok, disc, 0.0))
    a_safe = np.where(a > 0, a, 1.0)
    t_side = np.full(o.shape[0], np.inf)
    for sgn in (+1.0, -1.0):  # far root first, then near root overwrites where valid
        ts = (-b - sgn * sq) / (2 * a_safe)
        z = o[:, 2] + ts * d[:, 2]
        valid = ok & (ts > EPS) & (np.abs(z) <= h)
        t_side = np.where(valid & (ts < t_side), ts, t_side)
    inv_z = _safe_inv(d[:, 2])
    t_cap = np.full(o.shape[0], np.inf)
    cap_sign = np.zeros(o.shape[0])
    for zc in (h, -h):
        with np.errstate(invalid="ignore"):
            tc = (zc - o[:, 2]) * inv_z
        tc = np.where(np.isfinite(tc), tc, np.inf)
        x, y = o[:, 0] + np.where(np.isfinite(tc), tc, 0) * d[:, 0], o[:, 1] + np.where(np.isfinite(tc), tc, 0) * d[:, 1]
        valid = (tc > EPS) & (x * x + y * y <= r * r)
        better = valid & (tc < t_cap)
        t_cap = np.where(better, tc, t_cap)
        cap_sign = np.where(better, np.sign(zc), cap_sign)
    use_cap = t_cap < t_side
    t = np.where(use_cap, t_cap, t_side)
    p = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    n_side = np.stack([p[:, 0] / r, p[:, 1] / r, np.zeros(len(t))], axis=1)
    n_cap = np.stack([np.zeros(len(t)), np.zeros(len(t)), cap_sign], axis=1)
    n = np.where(use_cap[:, None], n_cap, n_side)
    uv_side = np.stack([np.arctan2(p[:, 1], p[:, 0]) * r, p[:, 2]], axis=1)
    uv = np.where(use_cap[:, None], p[:, :2], uv_side)
    return t, n, uv


def intersect_disc(o: np.ndarray, d: np.ndarray, r: float):
    inv_z = _safe_inv(d[:, 2])
    with np.errstate(invalid="ignore"):
        t = -o[:, 2] * inv_z
    t = np.where(np.isfinite(t), t, np.inf)
    p = o + np.where(np.isfinite(t), t, 0.0)[:, None] * d
    t = np.where((t > EPS) & (p[:, 0] ** 2 + p[:, 1] ** 2 <= r * r), t, np.inf)
    n = np.broadcast_to(np.array([0.0, 0.0, 1.0]), o.shape).copy()
    return t, n, p[:, :2].copy()

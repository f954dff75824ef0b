"""Volume rendering (NeRF eq. 3), nerf-pytorch's ``raw2outputs`` conventions, always composited in fp32."""
from __future__ import annotations

import torch

from nerfpipe.nerf.checks import check_same_shape, check_tensor

# nerf-pytorch: the last interval is "infinite", so a ray that reaches its last sample stops there.
LAST_DELTA = 1e10
# nerf-pytorch adds 1e-10 inside the transmittance product so cumprod never multiplies by an exact 0 in backward.
TRANSMITTANCE_EPS = 1e-10


def check_ray_samples(name_sigma: str, sigma: torch.Tensor, t: torch.Tensor) -> None:
    check_tensor(name_sigma, sigma, ndim=2)
    check_tensor("t", t, ndim=2)
    check_same_shape(name_sigma, sigma, "t", t)


def compute_weights(sigma: torch.Tensor, t: torch.Tensor, rays_d: torch.Tensor,
                    deltas: torch.Tensor | None = None) -> torch.Tensor:
    """w_i = T_i (1 - exp(-sigma_i delta_i)), T_i = prod_{j<i} (1 - alpha_j); (R, S) fp32.

    ``delta`` is measured in world units: t is a ray parameter and ``rays_d`` is not normalised, so delta *= |d|.
    ``deltas`` None: NeRF's t[i+1] - t[i] with an infinite last interval; else the interval of each sample in
    ray-parameter units, (R, S) or broadcastable (the occupancy sampler's equal bins, whose last one is finite).
    """
    check_ray_samples("sigma", sigma, t)
    check_tensor("rays_d", rays_d, ndim=2, last_dim=3)
    if rays_d.shape[0] != sigma.shape[0]:
        raise ValueError(f"rays_d has {rays_d.shape[0]} rays but sigma has {sigma.shape[0]} (shapes "
                         f"{tuple(rays_d.shape)} and {tuple(sigma.shape)})")
    sigma, t, rays_d = sigma.float(), t.float(), rays_d.float()
    if deltas is None:
        delta = t[:, 1:] - t[:, :-1]
        delta = torch.cat([delta, delta.new_full((delta.shape[0], 1), LAST_DELTA)], dim=-1)
    else:
        delta = deltas.float().expand_as(t)
    delta = delta * torch.linalg.vector_norm(rays_d, dim=-1, keepdim=True)
    alpha = 1.0 - torch.exp(-sigma * delta)
    # Exclusive cumprod: T_0 = 1, T_i = prod_{j<i} (1 - alpha_j + eps).
    ones = alpha.new_ones((alpha.shape[0], 1))
    trans = torch.cumprod(torch.cat([ones, 1.0 - alpha + TRANSMITTANCE_EPS], dim=-1), dim=-1)[:, :-1]
    return alpha * trans


def volume_render(sigma: torch.Tensor, rgb: torch.Tensor, t: torch.Tensor, rays_d: torch.Tensor, *,
                  white_background: bool, deltas: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
    """Composite per-sample density ``sigma`` (R, S) >= 0 and colour ``rgb`` (R, S, 3) at ray parameters ``t`` (R, S).

    Returns ``rgb`` (R, 3), ``depth`` (R,) = sum w t (ray-parameter units, like nerf-pytorch), ``acc`` (R,) = sum w,
    ``weights`` (R, S). ``white_background`` adds (1 - acc) to every channel (the Blender ``white_bkgd`` setting).
    ``deltas``: see :func:`compute_weights`.
    """
    check_tensor("rgb", rgb, ndim=3, last_dim=3)
    check_ray_samples("sigma", sigma, t)
    if rgb.shape[:2] != sigma.shape:
        raise ValueError(f"rgb has shape {tuple(rgb.shape)} but sigma has shape {tuple(sigma.shape)}; "
                         f"expected rgb (R, S, 3) matching sigma (R, S)")
    weights = compute_weights(sigma, t, rays_d, deltas)
    rgb_map = (weights[..., None] * rgb.float()).sum(dim=-2)
    depth = (weights * t.float()).sum(dim=-1)
    acc = weights.sum(dim=-1)
    if white_background:
        rgb_map = rgb_map + (1.0 - acc[..., None])
    return {"rgb": rgb_map, "depth": depth, "acc": acc, "weights": weights}


def recomposite(rgb: torch.Tensor, alpha: torch.Tensor, *, white_background: bool,
                background: torch.Tensor) -> torch.Tensor:
    """Pixels ``rgb`` (R, 3) composited on white (``white_background``) or black, with opacity ``alpha`` (R,), put
    on ``background`` (R, 3) instead: ``c*a + (1 - a) * background``."""
    check_tensor("rgb", rgb, ndim=2, last_dim=3)
    check_same_shape("background", background, "rgb", rgb)
    if alpha.shape != rgb.shape[:1]:
        raise ValueError(f"alpha has shape {tuple(alpha.shape)}; expected ({rgb.shape[0]},) for rgb {tuple(rgb.shape)}")
    clear = (1.0 - alpha)[:, None]
    premultiplied = rgb - clear if white_background else rgb
    return premultiplied + clear * background


def on_background(rendered: dict[str, torch.Tensor], background: torch.Tensor) -> dict[str, torch.Tensor]:
    """A :func:`volume_render` result composited on black, with ``background`` (R, 3) added where it is clear."""
    check_same_shape("background", background, "rgb", rendered["rgb"])
    return {**rendered, "rgb": rendered["rgb"] + (1.0 - rendered["acc"])[:, None] * background}

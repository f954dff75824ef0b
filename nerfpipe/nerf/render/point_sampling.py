"""Point sampling along rays: stratified samples over [near, far] and NeRF's hierarchical (inverse-CDF) importance
samples. (Which pixels a batch trains on is :mod:`nerfpipe.nerf.pixel_samplers`; the occupancy grid is :mod:`.occupancy`.)"""
from __future__ import annotations

import torch

from nerfpipe.nerf.checks import check_tensor

# nerf-pytorch's floor on the coarse weights: empty rays still get a (near) uniform pdf, and no bin has pdf 0.
PDF_EPS = 1e-5


def uniform_like(shape: tuple[int, ...], like: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """U[0, 1) on ``like``'s device; a generator on another device (e.g. a CPU one for CUDA rays) is honoured."""
    if generator is None:
        return torch.rand(shape, device=like.device, dtype=torch.float32)
    return torch.rand(shape, generator=generator, device=generator.device, dtype=torch.float32).to(like.device)


def ray_bounds(name: str, v, n_rays: int, like: torch.Tensor) -> torch.Tensor:
    """near/far as a float or a tensor of shape (), (R,) or (R, 1) -> (R, 1) fp32."""
    if not isinstance(v, torch.Tensor):
        return torch.full((n_rays, 1), float(v), device=like.device, dtype=torch.float32)
    check_tensor(name, v)
    if v.ndim == 0:
        return v.float().to(like.device).expand(n_rays, 1)
    if v.shape in ((n_rays,), (n_rays, 1)):
        return v.float().to(like.device).reshape(n_rays, 1)
    raise ValueError(f"{name}: expected a float or a tensor of shape (), ({n_rays},) or ({n_rays}, 1), "
                     f"got shape {tuple(v.shape)}")


def stratified_samples(rays_o: torch.Tensor, rays_d: torch.Tensor, near, far, n_samples: int, *, perturb: bool,
                       generator: torch.Generator | None = None, bins: str = "equal") -> torch.Tensor:
    """One sample per bin along [near, far]; (R, S) fp32, sorted along S.

    ``bins="equal"``: S equal bins of width (far - near) / S; perturb puts each sample uniformly inside its bin,
    otherwise at the bin midpoint. ``bins="linspace"``: nerf-pytorch / D-NeRF: the unperturbed samples are
    linspace(near, far, S) (both ends included) and perturb draws each inside [mid_{i-1}, mid_i] between the
    neighbouring midpoints, so the first and last bins are half as wide.
    """
    check_tensor("rays_o", rays_o, ndim=2, last_dim=3)
    check_tensor("rays_d", rays_d, ndim=2, last_dim=3)
    if rays_o.shape != rays_d.shape:
        raise ValueError(f"rays_o has shape {tuple(rays_o.shape)} but rays_d has shape {tuple(rays_d.shape)}")
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    if bins not in ("equal", "linspace"):
        raise ValueError(f"bins must be 'equal' or 'linspace', got {bins!r}")
    n_rays = rays_o.shape[0]
    near_t, far_t = ray_bounds("near", near, n_rays, rays_o), ray_bounds("far", far, n_rays, rays_o)
    if bins == "linspace":
        frac = torch.linspace(0.0, 1.0, n_samples, device=rays_o.device, dtype=torch.float32)
        t = near_t * (1.0 - frac) + far_t * frac                                  # (R, S)
        if not perturb or n_samples == 1:
            return t
        mids = 0.5 * (t[:, 1:] + t[:, :-1])
        lower, upper = torch.cat([t[:, :1], mids], dim=-1), torch.cat([mids, t[:, -1:]], dim=-1)
        return lower + (upper - lower) * uniform_like((n_rays, n_samples), rays_o, generator)
    edges = torch.linspace(0.0, 1.0, n_samples + 1, device=rays_o.device, dtype=torch.float32)
    edges = near_t * (1.0 - edges) + far_t * edges                              # (R, S+1)
    lower, upper = edges[:, :-1], edges[:, 1:]
    u = uniform_like((n_rays, n_samples), rays_o, generator) if perturb else torch.full_like(lower, 0.5)
    return lower + (upper - lower) * u


def sample_pdf(bins: torch.Tensor, weights: torch.Tensor, n_samples: int, *, deterministic: bool,
               generator: torch.Generator | None = None) -> torch.Tensor:
    """Draw ``n_samples`` from the piecewise-constant pdf with edges ``bins`` (R, B+1) and mass ``weights`` (R, B).

    Inverse-CDF sampling as nerf-pytorch's ``sample_pdf``: weights + 1e-5 (detached), u = linspace(0, 1) when
    ``deterministic`` else U[0, 1); each u is placed linearly inside the bin its CDF value falls in. Returns
    (R, n_samples) fp32, sorted along the last axis when ``deterministic`` (u is sorted; the map is monotone).
    """
    check_tensor("bins", bins, ndim=2)
    check_tensor("weights", weights, ndim=2)
    if bins.shape[0] != weights.shape[0] or bins.shape[1] != weights.shape[1] + 1:
        raise ValueError(f"bins must have one more edge than weights has bins: bins (R, B+1) and weights (R, B), got "
                         f"bins {tuple(bins.shape)} and weights {tuple(weights.shape)}")
    if weights.shape[1] < 1:
        raise ValueError(f"weights needs at least one bin, got shape {tuple(weights.shape)}")
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    bins = bins.detach().float()
    weights = weights.detach().float() + PDF_EPS
    pdf = weights / weights.sum(dim=-1, keepdim=True)
    cdf = torch.cumsum(pdf, dim=-1)
    cdf = torch.cat([torch.zeros_like(cdf[:, :1]), cdf], dim=-1)               # (R, B+1)
    n_rays = bins.shape[0]
    if deterministic:
        u = torch.linspace(0.0, 1.0, n_samples, device=bins.device).expand(n_rays, n_samples)
    else:
        u = uniform_like((n_rays, n_samples), bins, generator)
    u = u.contiguous()
    idx = torch.searchsorted(cdf, u, right=True)
    below = (idx - 1).clamp(min=0)
    above = idx.clamp(max=cdf.shape[-1] - 1)
    cdf_lo, cdf_hi = torch.gather(cdf, 1, below), torch.gather(cdf, 1, above)
    bin_lo, bin_hi = torch.gather(bins, 1, below), torch.gather(bins, 1, above)
    denom = cdf_hi - cdf_lo
    denom = torch.where(denom < PDF_EPS, torch.ones_like(denom), denom)       # nerf-pytorch: avoid 0/0
    frac = (u - cdf_lo) / denom
    return bin_lo + frac * (bin_hi - bin_lo)


def hierarchical_samples(t_coarse: torch.Tensor, weights_coarse: torch.Tensor, n_fine: int, *, deterministic: bool,
                         generator: torch.Generator | None = None) -> torch.Tensor:
    """NeRF's fine pass: ``n_fine`` importance samples, returned merged with ``t_coarse`` and sorted, (R, S + n_fine).

    As nerf-pytorch: the pdf's bins are the midpoints of the coarse t, so the interior weights w[1:-1] are used
    (the first and last coarse samples have no bin on both sides). The result is detached.
    """
    check_tensor("t_coarse", t_coarse, ndim=2)
    check_tensor("weights_coarse", weights_coarse, ndim=2)
    if t_coarse.shape != weights_coarse.shape:
        raise ValueError(f"t_coarse has shape {tuple(t_coarse.shape)} but weights_coarse has shape "
                         f"{tuple(weights_coarse.shape)}")
    if t_coarse.shape[1] < 3:
        raise ValueError(f"hierarchical sampling needs >= 3 coarse samples per ray, got shape {tuple(t_coarse.shape)}")
    t_coarse = t_coarse.detach().float()
    mids = 0.5 * (t_coarse[:, 1:] + t_coarse[:, :-1])
    t_fine = sample_pdf(mids, weights_coarse[:, 1:-1], n_fine, deterministic=deterministic, generator=generator)
    return torch.sort(torch.cat([t_coarse, t_fine.detach()], dim=-1), dim=-1).values

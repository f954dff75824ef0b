"""A NeRF model as the trainer and the evaluation use it: the field(s) of a field config (``config.nerf.FieldConfig``,
read by attribute: this layer imports no configs), its occupancy grid (``point_sampler: occupancy``), and rendering
of rays and whole views. Its file on disk is :mod:`nerfpipe.data.models`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np
import torch
from torch import nn

from nerfpipe.nerf.cameras import get_rays
from nerfpipe.nerf.fields import field_from_config
from nerfpipe.nerf.mlp import count_parameters
from nerfpipe.nerf.render import OccupancyGrid, grid_density_fn, render_image, render_rays


@dataclass(frozen=True)
class SpeedOptions:
    """Code paths that change a step's cost and not its result, chosen when a model is built (bench/levers.py
    measures each against its plain counterpart): network queries padded to a few fixed batch sizes (oneDNN reuses
    their kernels), ReLU in place, occupancy-grid updates through the density head only; and, for whole images,
    early ray termination (colour queried only where a sample's render weight reaches
    ``render.renderer.VISIBLE_WEIGHT``: each pixel moves by < 1e-4, bench/render_speed.py)."""
    pad_batches: bool = True
    inplace_relu: bool = True
    density_only_updates: bool = True
    early_termination: bool = True


@dataclass
class NeRFModel:
    """Coarse field, optional separate fine field, optional occupancy grid, and how to sample points along rays."""
    cfg: Any                 # a config.nerf.FieldConfig
    coarse: nn.Module
    fine: nn.Module | None = None
    grid: OccupancyGrid | None = None
    speed: SpeedOptions = SpeedOptions()

    @property
    def uses_time(self) -> bool:
        return bool(self.coarse.uses_time)

    def networks(self) -> Iterator[nn.Module]:
        yield self.coarse
        if self.fine is not None:
            yield self.fine

    def parameters(self) -> list[nn.Parameter]:
        return [p for m in self.networks() for p in m.parameters()]

    def parameter_count(self) -> int:
        return sum(count_parameters(m) for m in self.networks())

    def train(self, mode: bool = True) -> "NeRFModel":
        for m in self.networks():
            m.train(mode)
        return self

    def penalty(self) -> torch.Tensor | None:
        """The regularisation the fields ask for after a training forward (e.g. D-NeRF's ``deform_l1``), or None."""
        terms = [getattr(m, "penalty", None) for m in self.networks()]
        terms = [t for t in terms if t is not None]
        return sum(terms) if terms else None

    def all_finite(self) -> bool:
        return all(bool(torch.isfinite(p).all()) for p in self.parameters())

    def state_dict(self) -> dict:
        return {"coarse": self.coarse.state_dict(), "fine": None if self.fine is None else self.fine.state_dict(),
                "grid": None if self.grid is None else self.grid.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.coarse.load_state_dict(state["coarse"])
        if self.fine is not None:
            self.fine.load_state_dict(state["fine"])
        if self.grid is not None:
            self.grid.load_state_dict(state["grid"])

    def density_fn(self, generator: torch.Generator | None = None):
        """sigma(x) for grid updates (dynamic fields at a random time per point)."""
        return grid_density_fn(self.coarse, self.uses_time, generator, density_only=self.speed.density_only_updates,
                               pad_batches=self.speed.pad_batches)

    def render_rays(self, rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, times=None, perturb: bool,
                    white_background: bool, precision: str, generator: torch.Generator | None = None,
                    return_samples: bool = False) -> dict:
        return render_rays(rays_o, rays_d, near=near, far=far, coarse=self.coarse, fine=self.fine, times=times,
                           n_coarse=self.cfg.n_coarse, n_fine=self.cfg.n_fine, perturb=perturb,
                           white_background=white_background, precision=precision, generator=generator,
                           return_samples=return_samples, grid=self.grid, bins=self.cfg.stratified,
                           pad_batches=self.speed.pad_batches)

    @torch.no_grad()
    def render_image(self, rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, times=None,
                     white_background: bool, precision: str, chunk: int) -> dict[str, torch.Tensor]:
        return render_image(rays_o, rays_d, near=near, far=far, coarse=self.coarse, fine=self.fine, times=times,
                            n_coarse=self.cfg.n_coarse, n_fine=self.cfg.n_fine, perturb=False,
                            white_background=white_background, precision=precision, chunk=chunk, grid=self.grid,
                            bins=self.cfg.stratified, pad_batches=self.speed.pad_batches,
                            early_stop=self.speed.early_termination)


def build_model(cfg, device: torch.device, speed: SpeedOptions = SpeedOptions()) -> NeRFModel:
    """Fresh networks (initialised from the current torch seed) and a fully occupied grid for ``occupancy``."""
    coarse = field_from_config(cfg, inplace_relu=speed.inplace_relu).to(device)
    fine = field_from_config(cfg, inplace_relu=speed.inplace_relu).to(device) if cfg.fine_network else None
    grid = None
    if cfg.point_sampler == "occupancy":
        grid = OccupancyGrid(cfg.scene_bound, cfg.grid_resolution, cfg.grid_threshold, cfg.grid_decay,
                             cfg.grid_update_fraction).to(device)
    return NeRFModel(cfg, coarse, fine, grid, speed)


@torch.no_grad()
def render_views(model: NeRFModel, data, device: torch.device, *, precision: str, chunk: int,
                 indices=None) -> dict[str, np.ndarray]:
    """Render frames of ``data`` (all, or ``indices``) on ``data``'s background (white or black) at each frame's
    time: rgb (N, H, W, 3), depth and acc (N, H, W), as numpy."""
    was_training = model.coarse.training
    model.train(False)
    indices = list(range(len(data))) if indices is None else list(indices)
    out: dict[str, list] = {"rgb": [], "depth": [], "acc": []}
    for i in indices:
        o, d = get_rays(data.H, data.W, data.focal, torch.from_numpy(np.asarray(data.poses[i], np.float32)))
        t = None if data.times is None else float(data.times[i])
        res = model.render_image(o.to(device), d.to(device), near=data.near, far=data.far, times=t,
                                 white_background=data.white_background, precision=precision, chunk=chunk)
        for k in out:
            out[k].append(res[k].float().cpu().numpy())
    model.train(was_training)
    return {k: np.stack(v) for k, v in out.items()}


@torch.no_grad()
def render_poses(model: NeRFModel, poses, *, height: int, width: int, focal: float, near: float, far: float,
                 white_background: bool, precision: str, chunk: int, device: torch.device,
                 times: list[float] | None = None) -> list[np.ndarray]:
    """RGB (H, W, 3) renders from camera poses (and times, for dynamic fields): turntables and time sweeps."""
    model.train(False)
    images = []
    for k, pose in enumerate(poses):
        o, d = get_rays(height, width, focal, torch.as_tensor(np.asarray(pose, np.float32)))
        t = None if times is None else float(times[k])
        res = model.render_image(o.to(device), d.to(device), near=near, far=far, times=t,
                                 white_background=white_background, precision=precision, chunk=chunk)
        images.append(res["rgb"].float().cpu().numpy())
    return images

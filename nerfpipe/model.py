"""A NeRF model as the trainer and the evaluation use it: the field(s) of a :class:`FieldConfig`, its occupancy grid
(``point_sampler: occupancy``), rendering of rays and whole views, and its file on disk (``model.pt``).

Neither training nor evaluation code lives here, so evaluation can load and render a run without the trainer.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Iterator

import numpy as np
import torch
from torch import nn

from .cameras import get_rays
from .config.nerf import FieldConfig
from .data import SceneData
from .fields import make_field
from .mlp import count_parameters
from .render import OccupancyGrid, grid_density_fn, render_image, render_rays
from .utils import atomic_torch_save

MODEL_FILE = "model.pt"
SUMMARY_FILE = "summary.json"     # the training run's cost and state (timings: kept out of model.pt)


def field_kwargs(cfg: FieldConfig) -> dict:
    """make_field arguments of a config: only the knobs its field kind uses."""
    if cfg.field == "planes":
        return dict(resolutions=tuple(cfg.plane_resolutions), channels=cfg.plane_channels, depth=cfg.depth,
                    width=cfg.width, dir_freqs=cfg.dir_freqs, bound=cfg.scene_bound)
    kw = dict(depth=cfg.depth, width=cfg.width, skips=tuple(cfg.skips))
    if cfg.field != "nerf5d_nope":
        kw["xyz_freqs"] = cfg.xyz_freqs
    if cfg.field in ("nerf5d", "tnerf", "dnerf"):
        kw["dir_freqs"] = cfg.dir_freqs
    if cfg.field in ("tnerf", "dnerf"):
        kw["time_freqs"] = cfg.time_freqs
    if cfg.field == "dnerf":
        kw.update(deform_depth=cfg.deform_depth, deform_width=cfg.deform_width, deform_skips=tuple(cfg.deform_skips),
                  deform_l1=cfg.deform_l1 or 0.0, deform_head_init=cfg.deform_head_init or "uniform")
    return kw


def config_to_dict(cfg: FieldConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}


def config_from_dict(d: dict) -> FieldConfig:
    return FieldConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


@dataclass
class NeRFModel:
    """Coarse field, optional separate fine field, optional occupancy grid, and how to sample points along rays."""
    cfg: FieldConfig
    coarse: nn.Module
    fine: nn.Module | None = None
    grid: OccupancyGrid | None = None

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
        return grid_density_fn(self.coarse, self.uses_time, generator)

    def render_rays(self, rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, times=None, perturb: bool,
                    white_background: bool, precision: str, generator: torch.Generator | None = None,
                    return_samples: bool = False) -> dict:
        return render_rays(rays_o, rays_d, near=near, far=far, coarse=self.coarse, fine=self.fine, times=times,
                           n_coarse=self.cfg.n_coarse, n_fine=self.cfg.n_fine, perturb=perturb,
                           white_background=white_background, precision=precision, generator=generator,
                           return_samples=return_samples, grid=self.grid, bins=self.cfg.stratified)

    @torch.no_grad()
    def render_image(self, rays_o: torch.Tensor, rays_d: torch.Tensor, *, near, far, times=None,
                     white_background: bool, precision: str, chunk: int) -> dict[str, torch.Tensor]:
        return render_image(rays_o, rays_d, near=near, far=far, coarse=self.coarse, fine=self.fine, times=times,
                            n_coarse=self.cfg.n_coarse, n_fine=self.cfg.n_fine, perturb=False,
                            white_background=white_background, precision=precision, chunk=chunk, grid=self.grid,
                            bins=self.cfg.stratified)


def build_model(cfg: FieldConfig, device: torch.device) -> NeRFModel:
    """Fresh networks (initialised from the current torch seed) and a fully occupied grid for ``occupancy``."""
    coarse = make_field(cfg.field, **field_kwargs(cfg)).to(device)
    fine = make_field(cfg.field, **field_kwargs(cfg)).to(device) if cfg.fine_network else None
    grid = None
    if cfg.point_sampler == "occupancy":
        grid = OccupancyGrid(cfg.scene_bound, cfg.grid_resolution, cfg.grid_threshold, cfg.grid_decay,
                             cfg.grid_update_fraction).to(device)
    return NeRFModel(cfg, coarse, fine, grid)


def save_model(model: NeRFModel, path: str | Path, *, step: int, optimizer: dict | None = None) -> None:
    """The trained model (and its optimiser state, for fine-tuning) as one file; written atomically."""
    if not model.all_finite():
        raise FloatingPointError(f"non-finite weights at step {step}; not writing them to {path}")
    atomic_torch_save({"field_config": config_to_dict(model.cfg), "step": step, "model": model.state_dict(),
                       "optimizer": optimizer}, path)


def load_model(run: str | Path, device: torch.device) -> tuple[NeRFModel, dict]:
    """A model file (or a run folder holding ``model.pt``) -> (model, {"step", "optimizer", "path"})."""
    path = Path(run)
    if path.is_dir():
        path = path / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no trained model (did the training stage run?)")
    try:
        state = torch.load(path, map_location=device, weights_only=False)
        cfg = config_from_dict(state["field_config"])
    except Exception as exc:  # a truncated or foreign file: name it
        raise ValueError(f"{path}: not a nerfpipe model file ({type(exc).__name__}: {exc})") from exc
    model = build_model(cfg, device)
    model.load_state_dict(state["model"])
    return model, {"step": state["step"], "optimizer": state.get("optimizer"), "path": path}


@torch.no_grad()
def render_views(model: NeRFModel, data: SceneData, device: torch.device, *, precision: str, chunk: int,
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

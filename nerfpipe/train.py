"""NeRF trainer shared by the static (report Sec. 3) and dynamic (Sec. 4) stages.

Random rays across all training images (per-ray time for dynamic scenes), coarse + optional fine network, Adam with
exponential learning-rate decay, held-out PSNR every ``eval_every`` steps, TSV logs, and atomic checkpoints that a
killed run resumes from.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from . import metrics
from .config import FieldConfig, NeRFTrainConfig
from .data import SceneData
from .fields import make_field
from .image2d import fingerprint
from .mlp import count_parameters
from .rays import get_rays
from .render import OccupancyGrid, grid_density_fn, render_image, render_rays
from .tracking import StepLog
from .utils import atomic_torch_save, autocast, progress_bar, seed_everything, write_json

CHECKPOINT = "checkpoint.pt"
# Simulates a kill right after the checkpoint of this step is written (tests of `dvc repro` resuming).
STOP_AFTER_STEP_ENV = "NERFPIPE_STOP_AFTER_STEP"


# ------------------------------------------------------------------------------------------------- fields

def field_kwargs(cfg: FieldConfig) -> dict:
    kw = dict(depth=cfg.depth, width=cfg.width, skips=tuple(cfg.skips))
    if cfg.field != "nerf5d_nope":
        kw["xyz_freqs"] = cfg.xyz_freqs
    if cfg.field in ("nerf5d", "tnerf", "dnerf"):
        kw["dir_freqs"] = cfg.dir_freqs
    if cfg.field in ("tnerf", "dnerf"):
        kw["time_freqs"] = cfg.time_freqs
    if cfg.field == "dnerf":
        kw.update(deform_depth=cfg.deform_depth, deform_width=cfg.deform_width)
    return kw


def build_fields(cfg: FieldConfig, device: torch.device) -> tuple[nn.Module, nn.Module | None]:
    coarse = make_field(cfg.field, **field_kwargs(cfg)).to(device)
    fine = make_field(cfg.field, **field_kwargs(cfg)).to(device) if cfg.fine_network else None
    return coarse, fine


def build_grid(cfg: FieldConfig, device: torch.device) -> OccupancyGrid | None:
    """The occupancy grid of ``sampler: occupancy`` (fully occupied until its first update), else None."""
    if cfg.sampler != "occupancy":
        return None
    return OccupancyGrid(cfg.scene_bound, cfg.grid_resolution, cfg.grid_threshold).to(device)


# ------------------------------------------------------------------------------------------------- rays

@dataclass
class RayBank:
    """Every training pixel as a ray: origins, directions, colours, frame index and (dynamic) time."""
    rays_o: torch.Tensor    # (P, 3)
    rays_d: torch.Tensor    # (P, 3)
    rgb: torch.Tensor       # (P, 3)
    frame: torch.Tensor     # (P,) long
    times: torch.Tensor | None  # (P, 1)
    height: int
    width: int

    @property
    def n_frames(self) -> int:
        return int(self.frame.max()) + 1

    @classmethod
    def from_scene(cls, data: SceneData, device: torch.device) -> "RayBank":
        o, d = image_rays(data, device)
        n, h, w = len(data), data.H, data.W
        frame = torch.arange(n, device=device).repeat_interleave(h * w)
        times = None
        if data.times is not None:
            times = torch.from_numpy(np.asarray(data.times, np.float32)).to(device).repeat_interleave(h * w)[:, None]
        rgb = torch.from_numpy(data.images).to(device).reshape(-1, 3)
        return cls(o.reshape(-1, 3), d.reshape(-1, 3), rgb, frame, times, h, w)


def image_rays(data: SceneData, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """Rays of every frame: (N, H, W, 3) origins and directions."""
    poses = torch.from_numpy(np.asarray(data.poses, np.float32))
    pairs = [get_rays(data.H, data.W, data.focal, pose) for pose in poses]
    return torch.stack([p[0] for p in pairs]).to(device), torch.stack([p[1] for p in pairs]).to(device)


class RaySampler:
    """Draws ray indices: uniform over all pixels, proportional to per-pixel ``weights``, or (official D-NeRF)
    all rays of a batch from one random frame."""

    def __init__(self, bank: RayBank, batch: int, generator: torch.Generator, *, weights: torch.Tensor | None = None,
                 one_frame_per_batch: bool = False):
        n = bank.rays_o.shape[0]
        if weights is not None:
            if weights.shape != (n,):
                raise ValueError(f"sampler weights: expected shape ({n},), one per training pixel, got {tuple(weights.shape)}")
            if not torch.isfinite(weights).all() or (weights < 0).any() or weights.sum() <= 0:
                raise ValueError("sampler weights must be finite, non-negative and not all zero")
            weights = (weights / weights.sum()).float().cpu()
        self.bank, self.batch, self.generator = bank, batch, generator
        self.weights, self.one_frame = weights, one_frame_per_batch
        self.pixels_per_frame = bank.height * bank.width

    def sample(self) -> torch.Tensor:
        n = self.bank.rays_o.shape[0]
        if self.one_frame:
            frame = int(torch.randint(self.bank.n_frames, (1,), generator=self.generator))
            local = torch.randint(self.pixels_per_frame, (self.batch,), generator=self.generator)
            idx = frame * self.pixels_per_frame + local
        elif self.weights is not None:
            idx = torch.multinomial(self.weights, self.batch, replacement=True, generator=self.generator)
        else:
            idx = torch.randint(n, (self.batch,), generator=self.generator)
        return idx.to(self.bank.rays_o.device)


# ------------------------------------------------------------------------------------------------- evaluation

@torch.no_grad()
def render_views(coarse: nn.Module, fine: nn.Module | None, cfg: FieldConfig, data: SceneData, device: torch.device,
                 *, precision: str, chunk: int, indices=None, white_background: bool = True,
                 grid: OccupancyGrid | None = None) -> dict[str, np.ndarray]:
    """Render frames of ``data`` (all, or ``indices``): rgb (N, H, W, 3), depth and acc (N, H, W), in numpy."""
    was_training = coarse.training
    coarse.eval()
    if fine is not None:
        fine.eval()
    rays_o, rays_d = image_rays(data, device)
    indices = range(len(data)) if indices is None else indices
    out = {"rgb": [], "depth": [], "acc": []}
    for i in indices:
        t = None if data.times is None else float(data.times[i])
        res = render_image(rays_o[i], rays_d[i], near=data.near, far=data.far, coarse=coarse, fine=fine, times=t,
                           n_coarse=cfg.n_coarse, n_fine=cfg.n_fine, perturb=False,
                           white_background=white_background, precision=precision, chunk=chunk, grid=grid)
        for k in out:
            out[k].append(res[k].float().cpu().numpy())
    coarse.train(was_training)
    if fine is not None:
        fine.train(was_training)
    return {k: np.stack(v) for k, v in out.items()}


# ------------------------------------------------------------------------------------------------- training

@dataclass
class TrainSummary:
    steps: int
    train_seconds: float
    ms_per_step: float
    params: int
    final_val_psnr: float
    resumed_from: int
    samples_per_ray: float      # network queries per ray, mean over all steps


def evaluated_samples_per_ray(out: dict, cfg: FieldConfig) -> float:
    """Network queries per ray in one render_rays call: the cost measure behind ms/step."""
    if "samples_per_ray" in out["coarse"]:
        return float(out["coarse"]["samples_per_ray"].float().mean())
    return float(cfg.n_coarse + (cfg.n_coarse + cfg.n_fine if cfg.n_fine > 0 else 0))


def _all_finite(modules) -> bool:
    return all(torch.isfinite(p).all() for m in modules if m is not None for p in m.parameters())


def load_fields(run_dir: str | Path, device: torch.device) -> tuple[nn.Module, nn.Module | None, dict]:
    """The trained fields of a run folder (its checkpoint) and the checkpoint's metadata (field_config, step,
    train_cfg, grid: the occupancy grid or None)."""
    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no checkpoint (did the training stage run?)")
    state = torch.load(path, map_location=device, weights_only=False)
    cfg = FieldConfig(**{**state["field_config"], "skips": tuple(state["field_config"]["skips"])})
    coarse, fine = build_fields(cfg, device)
    coarse.load_state_dict(state["coarse"])
    if fine is not None:
        fine.load_state_dict(state["fine"])
    grid = build_grid(cfg, device)
    if grid is not None:
        grid.load_state_dict(state["grid"])
    return coarse, fine, {"field_config": cfg, "step": state["step"], "train_cfg": state.get("train_config"),
                          "grid": grid}


def train_nerf(field_cfg: FieldConfig, train_cfg: NeRFTrainConfig, train_data: SceneData, val_data: SceneData,
               run_dir: str | Path, *, log_dir: str | Path | None = None, device: torch.device,
               sampler_weights: torch.Tensor | None = None, init_from: str | Path | None = None,
               extra_fingerprint=None, progress: bool = True) -> TrainSummary:
    """Train ``field_cfg`` on ``train_data``; checkpoint into ``run_dir/checkpoint.pt`` and resume from it.

    ``init_from``: a run folder whose weights start this run (fine-tuning). ``sampler_weights``: per training pixel
    sampling weights (guided samplers). Logs: ``log_dir/train.tsv`` (loss, psnr, lr) and ``log_dir/val.tsv``.
    """
    dynamic = field_cfg.field in ("tnerf", "dnerf")
    if dynamic and train_data.times is None:
        raise ValueError(f"field {field_cfg.field!r} needs a dynamic scene with per-frame time; "
                         f"{train_data.root} has none")
    if train_cfg.one_time_per_batch and not dynamic:
        raise ValueError("one_time_per_batch applies to dynamic fields (tnerf, dnerf) only")
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    ckpt_path = run_dir / CHECKPOINT

    generator = seed_everything(train_cfg.seed)
    render_gen = torch.Generator(device=device).manual_seed(train_cfg.seed + 1)
    coarse, fine = build_fields(field_cfg, device)
    grid = build_grid(field_cfg, device)
    if init_from is not None:
        src_coarse, src_fine, src_meta = load_fields(init_from, device)
        coarse.load_state_dict(src_coarse.state_dict())
        if fine is not None and src_fine is not None:
            fine.load_state_dict(src_fine.state_dict())
        if grid is not None and src_meta["grid"] is not None and src_meta["grid"].resolution == grid.resolution:
            grid.load_state_dict(src_meta["grid"].state_dict())
    params = [p for m in (coarse, fine) if m is not None for p in m.parameters()]
    optimizer = torch.optim.Adam(params, lr=train_cfg.lr)
    gamma = (train_cfg.lr_final / train_cfg.lr) ** (1.0 / max(train_cfg.steps, 1))
    scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma)

    key = fingerprint(field_cfg, train_cfg, str(train_data.root), train_data.images.shape,
                      float(train_data.images[:, ::7, ::7].sum()), extra_fingerprint,
                      None if init_from is None else str(init_from))
    step, seconds_before, samples_total = 0, 0.0, 0.0
    if ckpt_path.is_file():
        state = torch.load(ckpt_path, map_location=device, weights_only=False)
        if state.get("fingerprint") == key:
            coarse.load_state_dict(state["coarse"])
            if fine is not None:
                fine.load_state_dict(state["fine"])
            if grid is not None:
                grid.load_state_dict(state["grid"])
            optimizer.load_state_dict(state["optimizer"])
            scheduler.load_state_dict(state["scheduler"])
            generator.set_state(state["generator"])
            render_gen.set_state(state["render_generator"])
            torch.set_rng_state(state["torch_rng"])
            step, seconds_before = state["step"], state["train_seconds"]
            samples_total = state.get("samples_total", 0.0)
            print(f"resuming from {ckpt_path} at step {step}")
    resumed_from = step

    def save(at_step: int, seconds: float) -> None:
        if not _all_finite((coarse, fine)):
            raise FloatingPointError(f"non-finite weights at step {at_step}; not writing them over {ckpt_path}")
        atomic_torch_save({
            "fingerprint": key, "step": at_step, "train_seconds": seconds, "samples_total": samples_total,
            "field_config": {**field_cfg.__dict__, "skips": list(field_cfg.skips)},
            "train_config": dict(train_cfg.__dict__),
            "coarse": coarse.state_dict(), "fine": None if fine is None else fine.state_dict(),
            "grid": None if grid is None else grid.state_dict(),
            "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(),
            "generator": generator.get_state(), "render_generator": render_gen.get_state(),
            "torch_rng": torch.get_rng_state()}, ckpt_path)

    bank = RayBank.from_scene(train_data, device)
    sampler = RaySampler(bank, train_cfg.batch_rays, generator, weights=sampler_weights,
                         one_frame_per_batch=train_cfg.one_time_per_batch)
    log = val_log = None
    if log_dir is not None:
        log = StepLog(Path(log_dir) / "train.tsv", ["loss", "psnr", "lr", "samples_per_ray"],
                      resume_from_step=step)
        val_log = StepLog(Path(log_dir) / "val.tsv", ["psnr", "ssim", "train_seconds"], resume_from_step=step)
    eval_idx = list(range(min(train_cfg.eval_views, len(val_data))))

    def evaluate(at_step: int, seconds: float, log_it: bool = True) -> float:
        views = render_views(coarse, fine, field_cfg, val_data, device, precision=train_cfg.precision,
                             chunk=train_cfg.chunk, indices=eval_idx, grid=grid)
        gt = val_data.images[eval_idx]
        psnr = float(np.mean([metrics.psnr(p, g) for p, g in zip(views["rgb"], gt)]))
        ssim = float(np.mean([metrics.ssim(p, g) for p, g in zip(views["rgb"], gt)]))
        if val_log is not None and log_it:
            val_log.log(at_step, psnr=psnr, ssim=ssim, train_seconds=seconds)
        return psnr

    coarse.train()
    if fine is not None:
        fine.train()
    train_seconds = seconds_before
    running, count, samples = 0.0, 0, 0.0
    final_val = math.nan
    bar = progress_bar(train_cfg.steps, f"train {field_cfg.field}", enabled=progress, initial=step, unit="step")
    density_fn = grid_density_fn(coarse, dynamic, render_gen) if grid is not None else None
    while step < train_cfg.steps:
        t0 = time.perf_counter()
        if grid is not None and step % train_cfg.grid_update_every == 0 and step > 0:
            with autocast(device, train_cfg.precision):
                grid.update(density_fn, render_gen)
        idx = sampler.sample()
        out = render_rays(bank.rays_o[idx], bank.rays_d[idx], near=train_data.near, far=train_data.far,
                          coarse=coarse, fine=fine, times=None if bank.times is None else bank.times[idx],
                          n_coarse=field_cfg.n_coarse, n_fine=field_cfg.n_fine, perturb=True,
                          white_background=train_data.white_background, precision=train_cfg.precision,
                          generator=render_gen, grid=grid)
        target = bank.rgb[idx]
        loss = torch.mean((out["coarse"]["rgb"] - target) ** 2)
        last = out["coarse"]
        if out["fine"] is not None:
            last = out["fine"]
            loss = loss + torch.mean((last["rgb"] - target) ** 2)
        if not torch.isfinite(loss):
            raise FloatingPointError(
                f"non-finite loss ({loss.item()}) at step {step + 1} of {field_cfg.field}; the last checkpoint "
                f"({ckpt_path}) holds finite weights. Lower the learning rate or use precision: fp32.")
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        scheduler.step()
        step += 1
        train_seconds += time.perf_counter() - t0
        running += float(torch.mean((last["rgb"].detach() - target) ** 2))
        per_ray = evaluated_samples_per_ray(out, field_cfg)
        samples += per_ray
        samples_total += per_ray
        count += 1
        if log is not None and (step % train_cfg.log_every == 0 or step == train_cfg.steps):
            mean = running / count
            log.log(step, loss=float(loss.detach()), psnr=metrics.mse_to_psnr(mean), lr=scheduler.get_last_lr()[0],
                    samples_per_ray=samples / count)
            bar.set_postfix(psnr=f"{metrics.mse_to_psnr(mean):.2f}")
            running, count, samples = 0.0, 0, 0.0
        if step % train_cfg.eval_every == 0 or step == train_cfg.steps:
            final_val = evaluate(step, train_seconds)
        if step % train_cfg.checkpoint_every == 0 or step == train_cfg.steps:
            save(step, train_seconds)
            if os.environ.get(STOP_AFTER_STEP_ENV) and step >= int(os.environ[STOP_AFTER_STEP_ENV]):
                raise SystemExit(f"stopped after the checkpoint of step {step} ({STOP_AFTER_STEP_ENV})")
        bar.update(1)
    bar.close()
    if math.isnan(final_val):  # resumed from a checkpoint of the last step: the curve has its row already
        final_val = evaluate(step, train_seconds, log_it=False)
    done = train_cfg.steps - resumed_from
    summary = TrainSummary(steps=train_cfg.steps, train_seconds=train_seconds,
                           ms_per_step=1e3 * (train_seconds - seconds_before) / max(done, 1) if done else math.nan,
                           params=sum(count_parameters(m) for m in (coarse, fine) if m is not None),
                           final_val_psnr=final_val, resumed_from=resumed_from,
                           samples_per_ray=samples_total / max(train_cfg.steps, 1))
    write_json(summary.__dict__, run_dir / "train_summary.json")
    return summary

"""NeRF trainer shared by the static (report Sec. 3), dynamic (Sec. 4) and fine-tuning (Secs. 5-6) stages.

Batches of rays from a pixel sampler (per-ray time for dynamic scenes), coarse + optional fine network or the
occupancy grid, Adam with exponential learning-rate decay, held-out PSNR every ``eval_every`` steps, DVCLive logs,
resume checkpoints (:mod:`nerfpipe.checkpoints`) and the trained model (:mod:`nerfpipe.model`) as its output.

``train_seconds`` is the wall time of the optimisation steps only: sampling, rendering, loss, backward, optimiser
and grid updates; evaluations, logging and checkpoint writes are excluded (the 2D fit counts the same way).
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, Protocol

import numpy as np
import torch

from . import metrics, provenance
from .capacity import chosen_field
from .checkpoints import ResumeStore
from .config.nerf import FieldConfig, NeRFTrainConfig
from .config.scenes import SceneLoadConfig
from .data import SceneData
from .data.from_config import load_split
from .model import MODEL_FILE, SUMMARY_FILE, NeRFModel, build_model, config_to_dict, load_model, render_views, save_model
from .pixel_sampler import OneFrameSampler, PixelSampler, RayBank
from .runs import RunLayout
from .runtime import autocast, make_adam, pick_device, resolve_precision, seed_everything
from .tracking import RunLog
from .utils import array_digest, fingerprint, peak_rss_mb, progress_bar, write_json
from .profiling import phase

# Simulates a kill right after the checkpoint of this step is written (tests of `dvc repro` resuming).
STOP_AFTER_STEP_ENV = "NERFPIPE_STOP_AFTER_STEP"


@dataclass
class StepContext:
    """What a hook sees after a step: the model, the pixel sampler, and the clocks so far."""
    step: int
    model: NeRFModel
    sampler: PixelSampler
    train_seconds: float
    sampler_seconds: float


class TrainHook(Protocol):
    """Work at chosen steps of a run (evaluations of a fine-tuning run, refreshing a weight map). Its time is not
    training time unless it says so (``counts_as_training``: then it is the sampler's time too); ``state`` /
    ``restore`` carry it across a resume."""
    counts_as_training: bool

    def due(self, step: int) -> bool: ...

    def __call__(self, ctx: StepContext) -> None: ...

    def state(self) -> dict: ...

    def restore(self, state: dict) -> None: ...


@dataclass
class TrainSummary:
    steps: int
    start_step: int
    train_seconds: float
    ms_per_step: float
    params: int
    final_val_psnr: float
    final_val_opacity: float      # mean accumulated opacity of the held-out renders: ~0 means a collapsed field
    resumed_from: int
    samples_per_ray: float        # network queries per ray, mean over the steps of this run
    seed: int
    sampler_seconds: float        # of train_seconds, spent drawing pixels (and refreshing guided samplers)
    peak_rss_mb: float
    grid_fallbacks: int = 0       # occupancy grid updates that found no density anywhere and kept the grid full
    occupied_fraction: float = math.nan
    pixel_sampler: dict = field(default_factory=dict)
    capacity_choice: str = ""     # the capacity candidate a `model: auto` member trained ("" otherwise)
    precision: str = ""           # what the configured precision resolved to on this machine (fp32 or bf16)


def queries_per_ray(out: dict, cfg: FieldConfig) -> float:
    """Network queries per ray in one render_rays call: the cost measure behind ms/step."""
    if "samples_per_ray" in out["coarse"]:
        return float(out["coarse"]["samples_per_ray"].float().mean())
    return float(cfg.n_coarse + (cfg.n_coarse + cfg.n_fine if cfg.n_fine > 0 else 0))


def default_pixel_sampler(bank: RayBank, train_cfg: NeRFTrainConfig, generator: torch.Generator) -> PixelSampler:
    if train_cfg.one_time_per_batch:
        return OneFrameSampler(bank.n_frames, bank.height * bank.width, train_cfg.batch_rays, generator,
                               bank.rays_o.device)
    return PixelSampler(bank.n_pixels, train_cfg.batch_rays, generator, bank.rays_o.device)


def data_digest(data: SceneData) -> str:
    return array_digest(data.images, data.poses, data.times, np.array([data.focal, data.near, data.far]))


def train_nerf(field_cfg: FieldConfig, train_cfg: NeRFTrainConfig, train_data: SceneData, val_data: SceneData,
               out_dir: str | Path, *, seed: int, device: torch.device, log_dir: str | Path | None = None,
               resume_dir: str | Path | None = None, init_from: str | Path | None = None,
               pixel_sampler: Callable[[RayBank, torch.Generator], PixelSampler] | None = None,
               hooks: tuple[TrainHook, ...] = (), code_version: str | None = None, lr_param: str = "train.lr",
               progress: bool = True) -> TrainSummary:
    """Train ``field_cfg`` on ``train_data`` until step ``train_cfg.steps``; write ``out_dir/model.pt`` and
    ``out_dir/summary.json``.

    ``init_from``: a model file or run folder to continue (fine-tuning): its weights, optimiser state, occupancy
    grid and step; the learning rate then decays from ``lr`` at that step to ``lr_final`` at ``steps``.
    ``resume_dir``: where resume checkpoints go (None: no checkpoints). ``pixel_sampler(bank, generator)``
    builds the batch sampler (default uniform, or one frame per batch). ``code_version`` joins the resume
    fingerprint (default: a digest of the trainer's own import closure). ``lr_param`` names the learning-rate
    knob in the error a diverging run raises.
    """
    dynamic = field_cfg.dynamic
    if dynamic and train_data.times is None:
        raise ValueError(f"field {field_cfg.field!r} needs a dynamic scene with per-frame time; "
                         f"{train_data.root} has none")
    if train_cfg.one_time_per_batch and not dynamic:
        raise ValueError("one_time_per_batch applies to dynamic fields (tnerf, dnerf) only")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)

    generator = seed_everything(seed)                      # pixel draws (CPU) and, via the global seed, init
    render_gen = torch.Generator(device=device).manual_seed(seed + 1)   # point jitter and grid updates
    if init_from is not None:
        model, start = load_model(init_from, device)
        if model.cfg != field_cfg:
            raise ValueError(f"{start['path']}: its field config differs from the one asked for")
        start_step, start_optimizer = start["step"], start["optimizer"]
    else:
        model, start_step, start_optimizer = build_model(field_cfg, device), 0, None
    if train_cfg.steps <= start_step:
        raise ValueError(f"train steps {train_cfg.steps} must exceed the starting step {start_step}")
    lr = train_cfg.lr * field_cfg.lr_scale     # the decay's ratio lr_final / lr is the same for every member
    optimizer = make_adam(model.parameters(), lr)
    if start_optimizer is not None:
        optimizer.load_state_dict(start_optimizer)
        for group in optimizer.param_groups:
            group["lr"] = lr
            group["initial_lr"] = lr
    span = train_cfg.steps - start_step
    gamma = (train_cfg.lr_final / train_cfg.lr) ** (1.0 / span)
    scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma)

    bank = RayBank.from_scene(train_data, device)
    sampler = (pixel_sampler or (lambda b, g: default_pixel_sampler(b, train_cfg, g)))(bank, generator)
    code_version = code_version or provenance.code_digest(Path(__file__))
    key = fingerprint(config_to_dict(field_cfg), asdict(train_cfg), seed, data_digest(train_data),
                      data_digest(val_data), code_version, sampler.describe(),
                      resolve_precision(train_cfg.precision, device),
                      None if init_from is None else array_digest(*[p.detach().cpu().numpy()
                                                                    for p in model.parameters()]))
    store = ResumeStore(resume_dir, key) if resume_dir is not None else None

    step, seconds_before, samples_total, sampler_seconds = start_step, 0.0, 0.0, 0.0
    log_files: dict[str, str] | None = None
    state = store.load() if store is not None else None
    if state is not None:
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        generator.set_state(state["generator"])
        render_gen.set_state(state["render_generator"])
        torch.set_rng_state(state["torch_rng"])
        step, seconds_before = state["step"], state["train_seconds"]
        samples_total, sampler_seconds = state["samples_total"], state["sampler_seconds"]
        log_files = state["log_files"]
        sampler.restore(state["sampler"])
        for hook, hook_state in zip(hooks, state["hooks"]):
            hook.restore(hook_state)
        print(f"resuming from {store.latest} at step {step}")
    resumed_from = step

    def save_checkpoint(at_step: int, seconds: float) -> None:
        if store is None:
            return
        if not model.all_finite():
            raise FloatingPointError(f"non-finite weights at step {at_step}; not writing them to {store.latest}")
        store.save({"step": at_step, "train_seconds": seconds, "samples_total": samples_total,
                    "sampler_seconds": sampler_seconds, "model": model.state_dict(),
                    "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(),
                    "generator": generator.get_state(), "render_generator": render_gen.get_state(),
                    "torch_rng": torch.get_rng_state(), "hooks": [h.state() for h in hooks],
                    "sampler": sampler.state(),
                    "log_files": log.snapshot() if log is not None else None})

    log = RunLog(log_dir, restore=log_files) if log_dir is not None else None
    eval_idx = list(range(min(train_cfg.eval_views, len(val_data))))

    def evaluate(at_step: int, seconds: float, log_it: bool = True) -> tuple[float, float]:
        views = render_views(model, val_data, device, precision=train_cfg.precision, chunk=train_cfg.chunk,
                             indices=eval_idx)
        gt = val_data.images[eval_idx]
        psnr = float(np.mean([metrics.psnr(p, g) for p, g in zip(views["rgb"], gt)]))
        ssim = float(np.mean([metrics.ssim(p, g) for p, g in zip(views["rgb"], gt)]))
        if log is not None and log_it:
            log.log(at_step, "val", psnr=psnr, ssim=ssim, train_seconds=seconds)
        return psnr, float(views["acc"].mean())

    model.train()
    train_seconds = seconds_before
    running, count, samples = 0.0, 0, 0.0
    final_val, final_opacity = math.nan, math.nan
    bar = progress_bar(train_cfg.steps - start_step, f"train {field_cfg.field}", enabled=progress,
                       initial=step - start_step, unit="step")
    density_fn = model.density_fn(render_gen) if model.grid is not None else None
    while step < train_cfg.steps:
        t0 = time.perf_counter()
        if model.grid is not None and step % train_cfg.grid_update_every == 0 and step > 0:
            with autocast(device, train_cfg.precision), phase("grid_update"):
                model.grid.update(density_fn, render_gen)
        t_draw = time.perf_counter()
        with phase("pixel_batch"):
            idx = sampler.sample()
            sampler_seconds += time.perf_counter() - t_draw
            rays_o, rays_d, target = bank.rays_o[idx], bank.rays_d[idx], bank.rgb[idx]
            times = None if bank.times is None else bank.times[idx]
        out = model.render_rays(rays_o, rays_d, near=train_data.near, far=train_data.far, times=times, perturb=True,
                                white_background=train_data.white_background, precision=train_cfg.precision,
                                generator=render_gen)
        loss = torch.mean((out["coarse"]["rgb"] - target) ** 2)
        last = out["coarse"]
        if out["fine"] is not None:
            last = out["fine"]
            loss = loss + torch.mean((last["rgb"] - target) ** 2)
        penalty = model.penalty()
        if penalty is not None:
            loss = loss + penalty
        if not torch.isfinite(loss):
            raise FloatingPointError(
                f"non-finite loss ({loss.item()}) at step {step + 1} of {field_cfg.field} with learning rate "
                f"{scheduler.get_last_lr()[0]:.3g}; lower {lr_param} (the last checkpoint holds finite weights) "
                f"or use precision: fp32")
        with phase("backward"):
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
        with phase("optimizer"):
            optimizer.step()
            scheduler.step()
        step += 1
        train_seconds += time.perf_counter() - t0
        running += float(torch.mean((last["rgb"].detach() - target) ** 2))
        per_ray = queries_per_ray(out, field_cfg)
        samples += per_ray
        samples_total += per_ray
        count += 1
        if log is not None and (step % train_cfg.log_every == 0 or step == train_cfg.steps):
            mean = running / count
            log.log(step, "train", loss=float(loss.detach()), psnr=metrics.mse_to_psnr(mean),
                    lr=scheduler.get_last_lr()[0], samples_per_ray=samples / count, train_seconds=train_seconds)
            bar.set_postfix(psnr=f"{metrics.mse_to_psnr(mean):.2f}")
            running, count, samples = 0.0, 0, 0.0
        for hook in hooks:
            if hook.due(step):
                t_hook = time.perf_counter()
                hook(StepContext(step, model, sampler, train_seconds, sampler_seconds))
                if hook.counts_as_training:
                    spent = time.perf_counter() - t_hook
                    train_seconds += spent
                    sampler_seconds += spent
                model.train()
        if step % train_cfg.eval_every == 0 or step == train_cfg.steps:
            final_val, final_opacity = evaluate(step, train_seconds)
            model.train()
        if step % train_cfg.checkpoint_every == 0 or step == train_cfg.steps:
            save_checkpoint(step, train_seconds)
            if os.environ.get(STOP_AFTER_STEP_ENV) and step >= int(os.environ[STOP_AFTER_STEP_ENV]):
                raise SystemExit(f"stopped after the checkpoint of step {step} ({STOP_AFTER_STEP_ENV})")
        bar.update(1)
    bar.close()
    if math.isnan(final_val):  # resumed from a checkpoint of the last step: the curve has its row already
        final_val, final_opacity = evaluate(step, train_seconds, log_it=False)
    done = train_cfg.steps - resumed_from
    save_model(model, out_dir / MODEL_FILE, step=step, optimizer=optimizer.state_dict())
    grid = model.grid
    summary = TrainSummary(
        steps=train_cfg.steps, start_step=start_step, train_seconds=train_seconds,
        ms_per_step=1e3 * (train_seconds - seconds_before) / done if done else math.nan,
        params=model.parameter_count(), final_val_psnr=final_val, final_val_opacity=final_opacity,
        resumed_from=resumed_from, samples_per_ray=samples_total / max(train_cfg.steps - start_step, 1), seed=seed,
        sampler_seconds=sampler_seconds, peak_rss_mb=peak_rss_mb(),
        grid_fallbacks=0 if grid is None else int(grid.fallbacks),
        occupied_fraction=math.nan if grid is None else grid.occupied_fraction, pixel_sampler=sampler.describe(),
        precision=resolve_precision(train_cfg.precision, device))
    write_json(asdict(summary), out_dir / SUMMARY_FILE)
    return summary


def train_member(stage: str, name: str, seed: int, field: FieldConfig | None, train: NeRFTrainConfig,
                 load_cfg: SceneLoadConfig, scene: str | Path, *, lr_param: str) -> TrainSummary:
    """A training stage's run ``<name>-<seed>``: load the scene, train into the run's layout, drop the resume
    checkpoints once the outputs are written. ``field`` None: the member is ``{model: auto}`` and trains the
    capacity stage's choice (recorded in the summary as ``capacity_choice``)."""
    layout = RunLayout.of(stage, name, seed)
    choice = ""
    if field is None:
        field, choice = chosen_field(stage, name)
    train_data = load_split(load_cfg, scene, "train", dynamic=field.dynamic)
    val = load_split(load_cfg, scene, "val", dynamic=field.dynamic, max_frames=train.eval_views)
    summary = train_nerf(field, train, train_data, val, layout.out, seed=seed, device=pick_device(),
                         log_dir=layout.logs, resume_dir=layout.resume, code_version=provenance.running_code_digest(),
                         lr_param=lr_param)
    if choice:
        summary.capacity_choice = choice
        write_json(asdict(summary), layout.out / SUMMARY_FILE)
    layout.drop_resume()     # the outputs are written: nothing left to resume
    return summary

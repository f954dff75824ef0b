"""NeRF trainer shared by the static (report Sec. 3), dynamic (Sec. 4) and fine-tuning (Secs. 5-6) stages.

Batches of rays from a pixel sampler (per-ray time for dynamic scenes), coarse + optional fine network or the
occupancy grid, Adam with exponential learning-rate decay, held-out PSNR every ``eval_every`` steps, DVCLive logs,
resume checkpoints (:mod:`.state`, :mod:`.checkpoints`) and the trained model (:mod:`nerfpipe.data.models`) as its
output. :class:`NeRFTrainer` is one run as setup / step / evaluate / checkpoint; :func:`train_nerf` runs its loop.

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

from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.core import provenance
from nerfpipe.core.files import write_json
from nerfpipe.core.hashing import array_digest, fingerprint
from nerfpipe.core.measure import peak_rss_mb, progress_bar
from nerfpipe.core.profiling import phase
from nerfpipe.core.runtime import autocast, make_adam, resolve_precision, seed_everything
from nerfpipe.data.loader import SceneData
from nerfpipe.data.models import MODEL_FILE, SUMMARY_FILE, config_to_dict, load_model, save_model
from nerfpipe.image import metrics
from nerfpipe.nerf.model import NeRFModel, SpeedOptions, build_model, render_views
from nerfpipe.nerf.pixel_samplers import OneFrameSampler, PixelSampler, RayBank, TimeCurriculumSampler
from nerfpipe.nerf.render.volume import on_background, recomposite
from nerfpipe.training.checkpoints import ResumeStore
from nerfpipe.training.logs import RunLog
from nerfpipe.training.state import TrainState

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
    stopped_at: int = 0           # the step a collapsed run stopped at (train.stop_collapsed_after); 0: ran to `steps`


def queries_per_ray(out: dict, cfg: FieldConfig) -> float:
    """Network queries per ray in one render_rays call: the cost measure behind ms/step."""
    if "samples_per_ray" in out["coarse"]:
        return float(out["coarse"]["samples_per_ray"].float().mean())
    return float(cfg.n_coarse + (cfg.n_coarse + cfg.n_fine if cfg.n_fine > 0 else 0))


def default_pixel_sampler(bank: RayBank, train_cfg: NeRFTrainConfig, generator: torch.Generator) -> PixelSampler:
    if train_cfg.time_curriculum > 0:
        return TimeCurriculumSampler(bank.times[::bank.height * bank.width, 0].cpu(), bank.height * bank.width,
                                     train_cfg.batch_rays,
                                     train_cfg.time_curriculum, generator, bank.rays_o.device,
                                     one_frame=train_cfg.one_time_per_batch)
    if train_cfg.one_time_per_batch:
        return OneFrameSampler(bank.n_frames, bank.height * bank.width, train_cfg.batch_rays, generator,
                               bank.rays_o.device)
    return PixelSampler(bank.n_pixels, train_cfg.batch_rays, generator, bank.rays_o.device)


def data_digest(data: SceneData) -> str:
    return array_digest(data.images, data.poses, data.times, np.array([data.focal, data.near, data.far]))


class NeRFTrainer:
    """One training run of ``field_cfg`` on ``train_data`` to step ``train_cfg.steps``.

    ``init_from``: a model file or run folder to continue (fine-tuning): its weights, optimiser state, occupancy
    grid and step; the learning rate then decays from ``lr`` at that step to ``lr_final`` at ``steps``.
    ``pixel_sampler(bank, generator)`` builds the batch sampler (default uniform, or one frame per batch).
    ``code_version`` joins the resume fingerprint (default: a digest of the trainer's own import closure).
    ``lr_param`` names the learning-rate knob in the error a diverging run raises. ``speed`` and ``fused_adam``
    choose code paths that change the cost of a step, not its result (bench/levers.py).
    """

    def __init__(self, field_cfg: FieldConfig, train_cfg: NeRFTrainConfig, train_data: SceneData,
                 val_data: SceneData, *, seed: int, device: torch.device, init_from: str | Path | None = None,
                 pixel_sampler: Callable[[RayBank, torch.Generator], PixelSampler] | None = None,
                 hooks: tuple[TrainHook, ...] = (), code_version: str | None = None, lr_param: str = "train.lr",
                 speed: SpeedOptions = SpeedOptions(), fused_adam: bool = True):
        if field_cfg.dynamic and train_data.times is None:
            raise ValueError(f"field {field_cfg.field!r} needs a dynamic scene with per-frame time; "
                             f"{train_data.root} has none")
        if (train_cfg.one_time_per_batch or train_cfg.time_curriculum) and not field_cfg.dynamic:
            raise ValueError("one_time_per_batch and time_curriculum apply to dynamic fields (tnerf, dnerf) only")
        self.field_cfg, self.cfg, self.train_data, self.val_data = field_cfg, train_cfg, train_data, val_data
        self.seed, self.device, self.hooks, self.lr_param = seed, device, tuple(hooks), lr_param
        self.generator = seed_everything(seed)                      # pixel draws (CPU) and, via the global seed, init
        self.render_gen = torch.Generator(device=device).manual_seed(seed + 1)   # point jitter and grid updates
        # background colours (background: random) from their own stream, so the scene background's draws stay as
        # they were
        self.background_gen = (torch.Generator(device=device).manual_seed(seed + 2)
                               if train_cfg.background == "random" else None)
        if init_from is not None:
            self.model, start = load_model(init_from, device, speed)
            if self.model.cfg != field_cfg:
                raise ValueError(f"{start['path']}: its field config differs from the one asked for")
            self.start_step, start_optimizer = start["step"], start["optimizer"]
        else:
            self.model, self.start_step, start_optimizer = build_model(field_cfg, device, speed), 0, None
        if train_cfg.steps <= self.start_step:
            raise ValueError(f"train steps {train_cfg.steps} must exceed the starting step {self.start_step}")
        lr = train_cfg.lr * field_cfg.lr_scale     # the decay's ratio lr_final / lr is the same for every member
        self.optimizer = make_adam(self.model.parameters(), lr, fused=fused_adam)
        if start_optimizer is not None:
            self.optimizer.load_state_dict(start_optimizer)
            for group in self.optimizer.param_groups:
                group["lr"] = lr
                group["initial_lr"] = lr
        gamma = (train_cfg.lr_final / train_cfg.lr) ** (1.0 / (train_cfg.steps - self.start_step))
        self.scheduler = torch.optim.lr_scheduler.ExponentialLR(self.optimizer, gamma)
        self.bank = RayBank.from_scene(train_data, device, with_alpha=train_cfg.background == "random")
        build_sampler = pixel_sampler or (lambda b, g: default_pixel_sampler(b, train_cfg, g))
        self.sampler = build_sampler(self.bank, self.generator)
        self.precision = resolve_precision(train_cfg.precision, device)
        self.fingerprint = fingerprint(
            config_to_dict(field_cfg), asdict(train_cfg), seed, data_digest(train_data), data_digest(val_data),
            code_version or provenance.code_digest(Path(__file__)), self.sampler.describe(), self.precision,
            None if init_from is None else array_digest(*[p.detach().cpu().numpy() for p in self.model.parameters()]))
        self.state = TrainState(self.start_step, 0.0, {"samples_total": 0.0, "sampler_seconds": 0.0,
                                                       "collapsed_evals": 0})
        self.resumed_from = self.start_step
        self.log: RunLog | None = None
        self.eval_indices = list(range(min(train_cfg.eval_views, len(val_data))))
        self.density_fn = self.model.density_fn(self.render_gen) if self.model.grid is not None else None
        self.window = {"mse": 0.0, "steps": 0, "samples": 0.0}      # the training log's running means

    # ------------------------------------------------------------------------------------------ setup
    def _stateful(self) -> dict:
        return {"model": self.model, "optimizer": self.optimizer, "scheduler": self.scheduler}

    def _generators(self) -> dict[str, torch.Generator]:
        generators = {"pixels": self.generator, "render": self.render_gen}
        if self.background_gen is not None:
            generators["background"] = self.background_gen
        return generators

    def resume(self, store: ResumeStore | None) -> None:
        """Continue from the newest good checkpoint of ``store``, if any (the run's fingerprint must match)."""
        loaded = TrainState.resume(store, self._stateful(), self._generators()) if store is not None else None
        if loaded is None:
            return
        self.state, extra = loaded
        self.sampler.restore(extra["sampler"])
        for hook, hook_state in zip(self.hooks, extra["hooks"]):
            hook.restore(hook_state)
        self.resumed_from = self.state.step
        print(f"resuming from {store.latest} at step {self.state.step}")

    def open_log(self, log_dir: str | Path | None) -> None:
        """DVCLive logs in ``log_dir``, continuing those of a resumed run."""
        self.log = RunLog(log_dir, restore=self.state.log_files) if log_dir is not None else None

    # ------------------------------------------------------------------------------------------ one step
    def step(self) -> torch.Tensor:
        """One optimisation step (grid update when due, a batch of rays, loss, backward, Adam, schedule); its
        wall time is training time. Returns the loss."""
        state, cfg, model = self.state, self.cfg, self.model
        t0 = time.perf_counter()
        if model.grid is not None and state.step % cfg.grid_update_every == 0 and state.step > 0:
            with autocast(self.device, cfg.precision), phase("grid_update"):
                model.grid.update(self.density_fn, self.render_gen)
        t_draw = time.perf_counter()
        with phase("pixel_batch"):
            idx = self.sampler.sample()
            state.counters["sampler_seconds"] += time.perf_counter() - t_draw
            bank = self.bank
            rays_o, rays_d, target = bank.rays_o[idx], bank.rays_d[idx], bank.rgb[idx]
            times = None if bank.times is None else bank.times[idx]
        white = self.train_data.white_background
        out = model.render_rays(rays_o, rays_d, near=self.train_data.near, far=self.train_data.far, times=times,
                                perturb=True, white_background=white and self.background_gen is None,
                                precision=cfg.precision, generator=self.render_gen)
        if self.background_gen is not None:
            background = torch.rand(target.shape, generator=self.background_gen, device=target.device)
            target = recomposite(target, bank.alpha[idx], white_background=white, background=background)
            out = {k: None if v is None else on_background(v, background) for k, v in out.items()}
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
                f"non-finite loss ({loss.item()}) at step {state.step + 1} of {self.field_cfg.field} with learning "
                f"rate {self.scheduler.get_last_lr()[0]:.3g}; lower {self.lr_param} (the last checkpoint holds "
                f"finite weights) or use precision: fp32")
        with phase("backward"):
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
        with phase("optimizer"):
            self.optimizer.step()
            self.scheduler.step()
        state.step += 1
        state.train_seconds += time.perf_counter() - t0
        per_ray = queries_per_ray(out, self.field_cfg)
        state.counters["samples_total"] += per_ray
        self.window["mse"] += float(torch.mean((last["rgb"].detach() - target) ** 2))
        self.window["steps"] += 1
        self.window["samples"] += per_ray
        return loss

    def log_training(self, loss: torch.Tensor) -> float:
        """One row of the training log (running means since the last row); returns its PSNR."""
        mean = self.window["mse"] / self.window["steps"]
        if self.log is not None:
            self.log.log(self.state.step, "train", loss=float(loss.detach()), psnr=metrics.mse_to_psnr(mean),
                         lr=self.scheduler.get_last_lr()[0], samples_per_ray=self.window["samples"] / self.window["steps"],
                         train_seconds=self.state.train_seconds)
        self.window = {"mse": 0.0, "steps": 0, "samples": 0.0}
        return metrics.mse_to_psnr(mean)

    def run_hooks(self) -> None:
        state = self.state
        for hook in self.hooks:
            if hook.due(state.step):
                t_hook = time.perf_counter()
                hook(StepContext(state.step, self.model, self.sampler, state.train_seconds,
                                 state.counters["sampler_seconds"]))
                if hook.counts_as_training:
                    spent = time.perf_counter() - t_hook
                    state.train_seconds += spent
                    state.counters["sampler_seconds"] += spent
                self.model.train()

    # ------------------------------------------------------------------------------------------ evaluate
    def evaluate(self, log_it: bool = True) -> tuple[float, float]:
        """PSNR and mean opacity of the held-out views (logged as the ``val`` series); not training time."""
        views = render_views(self.model, self.val_data, self.device, precision=self.cfg.precision,
                             chunk=self.cfg.chunk, indices=self.eval_indices)
        gt = self.val_data.images[self.eval_indices]
        psnr = float(np.mean([metrics.psnr(p, g) for p, g in zip(views["rgb"], gt)]))
        ssim = float(np.mean([metrics.ssim(p, g) for p, g in zip(views["rgb"], gt)]))
        if self.log is not None and log_it:
            self.log.log(self.state.step, "val", psnr=psnr, ssim=ssim, train_seconds=self.state.train_seconds)
        self.model.train()
        return psnr, float(views["acc"].mean())

    # ------------------------------------------------------------------------------------------ checkpoint
    def checkpoint(self, store: ResumeStore | None) -> None:
        """Save everything a resumed run needs; never non-finite weights."""
        if store is None:
            return
        if not self.model.all_finite():
            raise FloatingPointError(f"non-finite weights at step {self.state.step}; not writing them to "
                                     f"{store.latest}")
        self.state.log_files = self.log.snapshot() if self.log is not None else None
        self.state.save(store, self._stateful(), self._generators(),
                        extra={"sampler": self.sampler.state(), "hooks": [h.state() for h in self.hooks]})

    def collapsed(self, opacity: float) -> bool:
        """Count an evaluation that found the field empty; True once ``stop_collapsed_after`` did in a row."""
        counters = self.state.counters
        empty = not opacity >= self.cfg.collapse_opacity             # NaN too
        counters["collapsed_evals"] = counters.get("collapsed_evals", 0) + 1 if empty else 0
        return self.stop_due()

    def stop_due(self) -> bool:
        return 0 < self.cfg.stop_collapsed_after <= self.state.counters.get("collapsed_evals", 0)

    def summary(self, final_val: float, final_opacity: float, stopped: bool = False) -> TrainSummary:
        cfg, state, grid = self.cfg, self.state, self.model.grid
        done = state.step - self.resumed_from
        return TrainSummary(
            steps=cfg.steps, start_step=self.start_step, train_seconds=state.train_seconds,
            ms_per_step=1e3 * (state.train_seconds - self._seconds_at_resume) / done if done else math.nan,
            params=self.model.parameter_count(), final_val_psnr=final_val, final_val_opacity=final_opacity,
            resumed_from=self.resumed_from,
            samples_per_ray=state.counters["samples_total"] / max(state.step - self.start_step, 1), seed=self.seed,
            sampler_seconds=state.counters["sampler_seconds"], peak_rss_mb=peak_rss_mb(),
            grid_fallbacks=0 if grid is None else int(grid.fallbacks),
            occupied_fraction=math.nan if grid is None else grid.occupied_fraction,
            pixel_sampler=self.sampler.describe(), precision=self.precision, stopped_at=state.step if stopped else 0)

    # ------------------------------------------------------------------------------------------ the loop
    def train(self, out_dir: str | Path, *, store: ResumeStore | None = None, progress: bool = True) -> TrainSummary:
        """Steps to ``train_cfg.steps`` with logs, hooks, evaluations every ``eval_every`` and checkpoints every
        ``checkpoint_every`` steps (fewer where ``stop_collapsed_after`` evaluations in a row found the field empty);
        writes ``out_dir/model.pt`` and ``out_dir/summary.json``."""
        cfg, state = self.cfg, self.state
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        self._seconds_at_resume = state.train_seconds
        self.model.train()
        final_val, final_opacity = math.nan, math.nan
        stopped = self.stop_due()      # resumed from the checkpoint a collapsed run stopped at
        bar = progress_bar(cfg.steps - self.start_step, f"train {self.field_cfg.field}", enabled=progress,
                           initial=state.step - self.start_step, unit="step")
        while state.step < cfg.steps and not stopped:
            loss = self.step()
            if state.step % cfg.log_every == 0 or state.step == cfg.steps:
                bar.set_postfix(psnr=f"{self.log_training(loss):.2f}")
            self.run_hooks()
            if state.step % cfg.eval_every == 0 or state.step == cfg.steps:
                final_val, final_opacity = self.evaluate()
                stopped = self.collapsed(final_opacity)
            if state.step % cfg.checkpoint_every == 0 or state.step == cfg.steps or stopped:
                self.checkpoint(store)
                if os.environ.get(STOP_AFTER_STEP_ENV) and state.step >= int(os.environ[STOP_AFTER_STEP_ENV]):
                    raise SystemExit(f"stopped after the checkpoint of step {state.step} ({STOP_AFTER_STEP_ENV})")
            bar.update(1)
            if stopped:
                print(f"stopping {self.field_cfg.field} at step {state.step}: {cfg.stop_collapsed_after} evaluations "
                      f"in a row found it collapsed (held-out opacity {final_opacity:.4f} < {cfg.collapse_opacity})")
                break
        bar.close()
        if math.isnan(final_val):  # resumed from a checkpoint of the last step: the curve has its row already
            final_val, final_opacity = self.evaluate(log_it=False)
        save_model(self.model, out_dir / MODEL_FILE, step=state.step, optimizer=self.optimizer.state_dict())
        summary = self.summary(final_val, final_opacity, stopped)
        write_json(asdict(summary), out_dir / SUMMARY_FILE)
        return summary


def train_nerf(field_cfg: FieldConfig, train_cfg: NeRFTrainConfig, train_data: SceneData, val_data: SceneData,
               out_dir: str | Path, *, seed: int, device: torch.device, log_dir: str | Path | None = None,
               resume_dir: str | Path | None = None, progress: bool = True, **options) -> TrainSummary:
    """Train ``field_cfg`` on ``train_data`` until step ``train_cfg.steps``; write ``out_dir/model.pt`` and
    ``out_dir/summary.json``. ``resume_dir``: where resume checkpoints go (None: no checkpoints); ``options``: those
    of :class:`NeRFTrainer` (init_from, pixel_sampler, hooks, code_version, lr_param, speed, fused_adam)."""
    trainer = NeRFTrainer(field_cfg, train_cfg, train_data, val_data, seed=seed, device=device, **options)
    store = ResumeStore(resume_dir, trainer.fingerprint) if resume_dir is not None else None
    trainer.resume(store)
    trainer.open_log(log_dir)
    return trainer.train(out_dir, store=store, progress=progress)

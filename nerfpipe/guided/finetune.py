"""Guided fine-tuning (report Secs. 5-6): continue a pretrained dynamic model with a pixel sampler, and evaluate it
on the test frames at later steps.

Every run of a comparison starts from the same pretrained model file (weights, optimiser state, occupancy grid and
step), trains with the same rays per step and learning-rate schedule, and is evaluated at the same steps on the
same frames; only the pixel sampler differs. The evaluations are hooks of the trainer, so a killed run resumes
with the evaluations it had already made.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np
import torch

from nerfpipe.config.finetune import FinetuneEvalConfig, FinetuneTrainConfig, MSEMapConfig
from nerfpipe.config.nerf import NeRFTrainConfig
from nerfpipe.data.loader import SceneData
from nerfpipe.data.models import VIEWS_FILE, load_model
from nerfpipe.evaluation.scoring import view_metrics
from nerfpipe.guided.weightmaps import mse_weights
from nerfpipe.image.io import to_uint8
from nerfpipe.nerf.model import render_views
from nerfpipe.nerf.pixel_samplers import SAMPLERS
from nerfpipe.training.trainer import StepContext, TrainSummary, train_nerf

SCORE_KEYS = ("psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static")


class EvalHook:
    """Scores the test frames at the given steps (not training time); keeps each step's renders."""
    counts_as_training = False

    def __init__(self, steps: tuple[int, ...], test: SceneData, cfg: FinetuneEvalConfig, device: torch.device):
        self.steps, self.test, self.cfg, self.device = set(steps), test, cfg, device
        self.results: dict[int, dict] = {}
        self.renders: dict[int, np.ndarray] = {}
        n = len(test) if cfg.max_views == 0 else min(cfg.max_views, len(test))
        self.indices = list(range(n))

    def due(self, step: int) -> bool:
        return step in self.steps

    def __call__(self, ctx: StepContext) -> None:
        views = render_views(ctx.model, self.test, self.device, precision=self.cfg.precision, chunk=self.cfg.chunk,
                             indices=self.indices)
        masks = None if self.test.masks is None else self.test.masks[self.indices]
        res = view_metrics(views["rgb"], self.test.images[self.indices], masks)
        res.update(train_seconds=ctx.train_seconds, sampler_seconds=ctx.sampler_seconds)
        self.results[ctx.step] = res
        self.renders[ctx.step] = to_uint8(views["rgb"])

    def state(self) -> dict:
        return {"results": self.results, "renders": self.renders}

    def restore(self, state: dict) -> None:
        self.results, self.renders = dict(state["results"]), dict(state["renders"])


class MSERefreshHook:
    """Rebuilds the MSE-patch map from the current model every ``every`` steps (instant-ngp and torch-ngp rebuild
    their error maps as training goes); its time is the sampler's."""
    counts_as_training = True

    def __init__(self, every: int, train: SceneData, cfg: MSEMapConfig, device: torch.device):
        self.every, self.train, self.cfg, self.device = every, train, cfg, device

    def due(self, step: int) -> bool:
        return step % self.every == 0

    def __call__(self, ctx: StepContext) -> None:
        renders = render_views(ctx.model, self.train, self.device, precision=self.cfg.precision, chunk=self.cfg.chunk)
        weights, _ = mse_weights(renders["rgb"], self.train.images, self.cfg.patch, self.cfg.exponent)
        ctx.sampler.refresh(weights)

    def state(self) -> dict:
        return {}                   # the refreshed map travels with the sampler's state

    def restore(self, state: dict) -> None:
        pass


def finetune_run(pretrained: str | Path, sampler: str, train_cfg: FinetuneTrainConfig, eval_cfg: FinetuneEvalConfig,
                 steps: tuple[int, ...], train: SceneData, val: SceneData, test: SceneData, out_dir: str | Path, *,
                 seed: int, device: torch.device, knobs=None, maps: Mapping[str, np.ndarray] | None = None,
                 mse_map: MSEMapConfig | None = None, log_dir: str | Path | None = None,
                 resume_dir: str | Path | None = None, code_version: str | None = None,
                 lr_param: str = "finetune.train.lr", progress: bool = True) -> tuple[TrainSummary, dict[int, dict]]:
    """Fine-tune the model in ``pretrained`` from its step to ``steps[-1]`` with pixel sampler ``sampler`` (a key of
    :data:`SAMPLERS`; ``knobs`` its knobs, default theirs; ``maps`` the arrays of its weight map), scoring ``test``
    at every step of ``steps``; writes ``out_dir/views.npz`` (the renders of every evaluation). An MSE sampler with
    ``refresh_every`` > 0 rebuilds its map from the current model with ``mse_map``'s patch and exponent. Returns the
    training summary and ``{step: metrics}``."""
    kind = SAMPLERS[sampler]
    knobs = kind.knobs() if knobs is None else knobs
    start, _ = load_model(pretrained, device)
    nerf_cfg = NeRFTrainConfig(steps=steps[-1], batch_rays=train_cfg.batch_rays, lr=train_cfg.lr,
                               lr_final=train_cfg.lr_final, precision=train_cfg.precision,
                               log_every=train_cfg.log_every, eval_every=10 ** 9, eval_views=len(val),
                               checkpoint_every=train_cfg.checkpoint_every, chunk=train_cfg.chunk,
                               one_time_per_batch=False, grid_update_every=train_cfg.grid_update_every,
                               stop_collapsed_after=0)
    evaluator = EvalHook(steps, test, eval_cfg, device)
    hooks: list = [evaluator]
    refresh_every = getattr(knobs, "refresh_every", 0)
    if refresh_every > 0:
        if mse_map is None:
            raise ValueError("refresh_every > 0 needs the MSE map's config (patch, exponent)")
        hooks.append(MSERefreshHook(refresh_every, train, mse_map, device))
    summary = train_nerf(
        start.cfg, nerf_cfg, train, val, out_dir, seed=seed, device=device, log_dir=log_dir, resume_dir=resume_dir,
        init_from=pretrained, hooks=tuple(hooks), code_version=code_version, lr_param=lr_param, progress=progress,
        pixel_sampler=lambda bank, gen: kind.build(bank, train_cfg.batch_rays, gen, knobs, maps or {}))
    np.savez_compressed(Path(out_dir) / VIEWS_FILE, **{f"step_{k}": v for k, v in sorted(evaluator.renders.items())})
    return summary, dict(sorted(evaluator.results.items()))


def run_metrics(model: str, kind: str, seed: int, summary: TrainSummary, results: dict[int, dict],
                map_seconds: float) -> dict:
    """The metrics file of a fine-tuning run: the last evaluation's scores at the top level (so `dvc metrics show`
    reads as a table) and every evaluation under ``steps``."""
    last = results[max(results)]
    keys = [k for k in last if k in SCORE_KEYS or (isinstance(last[k], float) and k not in
                                                   ("psnr_min_view", "train_seconds", "sampler_seconds"))]
    return {"model": model, "sampler": kind, "seed": seed, "start_step": summary.start_step, "step": max(results),
            **{k: last[k] for k in keys}, "train_seconds": summary.train_seconds,
            "sampler_seconds": summary.sampler_seconds, "map_seconds": map_seconds,
            "sampler_fallback": summary.pixel_sampler.get("fallback"), "precision": summary.precision,
            "peak_rss_mb": summary.peak_rss_mb,
            "steps": {str(step): {k: r.get(k, math.nan) for k in (*keys, "train_seconds", "sampler_seconds")}
                      for step, r in results.items()}}

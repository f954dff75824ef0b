"""Guided fine-tuning (report Secs. 5-6): continue a pretrained dynamic model with a pixel sampler and keep its
model at later steps, for ``eval_finetune`` to score.

Every run of a comparison starts from the same pretrained model file (weights, optimiser state, occupancy grid and
step), trains with the same rays per step and learning-rate schedule and keeps its model at the same steps; only the
pixel sampler differs. Training never reads the test frames, so an evaluation edit retrains nothing. The snapshots
are a hook of the trainer, so a killed run resumes with the snapshots it had already taken.
"""
from __future__ import annotations

import copy
from pathlib import Path
from typing import Mapping

import numpy as np
import torch

from nerfpipe.config.finetune import FinetuneTrainConfig, MSEMapConfig
from nerfpipe.config.nerf import NeRFTrainConfig
from nerfpipe.data.loader import SceneData
from nerfpipe.data.models import load_model, save_weights, snapshot_file
from nerfpipe.guided.weightmaps import mse_weights
from nerfpipe.nerf.model import render_views
from nerfpipe.nerf.pixel_samplers import SAMPLERS
from nerfpipe.training.trainer import StepContext, TrainSummary, train_nerf


def _cpu_copy(state):
    """A state dict (tensors and the extra states nested in it) copied to the CPU: later steps must not change it."""
    if isinstance(state, torch.Tensor):
        return state.detach().to("cpu", copy=True)
    if isinstance(state, dict):
        return type(state)((k, _cpu_copy(v)) for k, v in state.items())
    return copy.deepcopy(state)


class SnapshotHook:
    """Keeps the model's weights (and occupancy grid) and the clocks at the given steps (not training time)."""
    counts_as_training = False

    def __init__(self, steps: tuple[int, ...]):
        self.steps = set(steps)
        self.weights: dict[int, dict] = {}
        self.clocks: dict[int, dict] = {}

    def due(self, step: int) -> bool:
        return step in self.steps

    def __call__(self, ctx: StepContext) -> None:
        if not ctx.model.all_finite():
            raise FloatingPointError(f"non-finite weights at step {ctx.step}; no snapshot of them")
        self.weights[ctx.step] = _cpu_copy(ctx.model.state_dict())
        self.clocks[ctx.step] = {"train_seconds": ctx.train_seconds, "sampler_seconds": ctx.sampler_seconds}

    def state(self) -> dict:
        return {"weights": self.weights, "clocks": self.clocks}

    def restore(self, state: dict) -> None:
        self.weights, self.clocks = dict(state["weights"]), dict(state["clocks"])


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


def finetune_run(pretrained: str | Path, sampler: str, train_cfg: FinetuneTrainConfig, steps: tuple[int, ...],
                 train: SceneData, val: SceneData, out_dir: str | Path, *, seed: int, device: torch.device,
                 knobs=None, maps: Mapping[str, np.ndarray] | None = None, mse_map: MSEMapConfig | None = None,
                 log_dir: str | Path | None = None, resume_dir: str | Path | None = None,
                 code_version: str | None = None, lr_param: str = "finetune.train.lr", progress: bool = True
                 ) -> tuple[TrainSummary, dict[int, dict]]:
    """Fine-tune the model in ``pretrained`` from its step to ``steps[-1]`` with pixel sampler ``sampler`` (a key of
    :data:`SAMPLERS`; ``knobs`` its knobs, default theirs; ``maps`` the arrays of its weight map), keeping the model
    of every step of ``steps`` as ``out_dir/snapshots/step_<k>.pt``. An MSE sampler with ``refresh_every`` > 0
    rebuilds its map from the current model with ``mse_map``'s patch and exponent. Returns the training summary and
    ``{step: {"train_seconds", "sampler_seconds"}}`` (the clocks at each snapshot)."""
    kind = SAMPLERS[sampler]
    knobs = kind.knobs() if knobs is None else knobs
    start, _ = load_model(pretrained, device)
    nerf_cfg = NeRFTrainConfig(steps=steps[-1], batch_rays=train_cfg.batch_rays, lr=train_cfg.lr,
                               lr_final=train_cfg.lr_final, precision=train_cfg.precision,
                               log_every=train_cfg.log_every, eval_every=10 ** 9, eval_views=len(val),
                               checkpoint_every=train_cfg.checkpoint_every, chunk=train_cfg.chunk,
                               one_time_per_batch=False, grid_update_every=train_cfg.grid_update_every,
                               stop_collapsed_after=0)
    snapshots = SnapshotHook(steps)
    hooks: list = [snapshots]
    refresh_every = getattr(knobs, "refresh_every", 0)
    if refresh_every > 0:
        if mse_map is None:
            raise ValueError("refresh_every > 0 needs the MSE map's config (patch, exponent)")
        hooks.append(MSERefreshHook(refresh_every, train, mse_map, device))
    summary = train_nerf(
        start.cfg, nerf_cfg, train, val, out_dir, seed=seed, device=device, log_dir=log_dir, resume_dir=resume_dir,
        init_from=pretrained, hooks=tuple(hooks), code_version=code_version, lr_param=lr_param, progress=progress,
        pixel_sampler=lambda bank, gen: kind.build(bank, train_cfg.batch_rays, gen, knobs, maps or {}))
    for step, weights in sorted(snapshots.weights.items()):
        save_weights(start.cfg, weights, snapshot_file(out_dir, step), step=step)
    return summary, dict(sorted(snapshots.clocks.items()))


def run_record(model: str, kind: str, seed: int, start_seed: int, summary: TrainSummary, clocks: dict[int, dict]
               ) -> dict:
    """What a fine-tuning run tells its evaluation (``runs/finetune/<run>/finetune.json``): the run, its costs and
    the clocks at every snapshot step."""
    return {"model": model, "sampler": kind, "seed": seed, "start_seed": start_seed, "start_step": summary.start_step,
            "step": max(clocks), "train_seconds": summary.train_seconds, "sampler_seconds": summary.sampler_seconds,
            "sampler_fallback": summary.pixel_sampler.get("fallback"),
            "precision": summary.precision, "peak_rss_mb": summary.peak_rss_mb,
            "steps": {str(step): c for step, c in clocks.items()}}

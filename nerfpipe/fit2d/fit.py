"""2D fit of one image by a coordinate MLP with positional encoding (report Sec. 2, Table 1).

Pixel centres in [-1, 1] are encoded with the paper's gamma(p) = (sin(2^k pi p), cos(2^k pi p)). ``train_seconds``
is the wall time of the optimisation steps (forward, backward, Adam) only; logging, checkpoint writes and the
final reconstruction are excluded, as in the NeRF trainer.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig
from nerfpipe.core.hashing import array_digest, fingerprint
from nerfpipe.core.measure import progress_bar
from nerfpipe.core.runtime import autocast, make_adam, resolve_precision, seed_everything
from nerfpipe.image import metrics
from nerfpipe.nerf.encoding import PAPER_BASE, PositionalEncoding
from nerfpipe.nerf.mlp import MLP, count_parameters
from nerfpipe.training.checkpoints import ResumeStore
from nerfpipe.training.logs import RunLog
from nerfpipe.training.state import TrainState

# ------------------------------------------------------------------------------------------------- model

def pixel_coordinates(height: int, width: int) -> torch.Tensor:
    """Pixel centres as (H*W, 2) (x, y) in [-1, 1], row-major like the image."""
    ys = (torch.arange(height, dtype=torch.float32) + 0.5) / height * 2 - 1
    xs = (torch.arange(width, dtype=torch.float32) + 0.5) / width * 2 - 1
    yy, xx = torch.meshgrid(ys, xs, indexing="ij")
    return torch.stack([xx, yy], dim=-1).reshape(-1, 2)


class ImageField(nn.Module):
    """(x, y) -> RGB: PE (or raw coordinates) into an MLP of ``layers`` hidden layers and a sigmoid head."""

    def __init__(self, cfg: Fit2DModelConfig):
        super().__init__()
        self.encoding = PositionalEncoding(2, cfg.freqs if cfg.pe else None, base=PAPER_BASE)
        self.mlp = MLP(self.encoding.out_dim, 3, depth=cfg.layers, width=cfg.width, out_activation="sigmoid")

    def forward(self, xy: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.encoding(xy))


@dataclass
class Fit2DResult:
    recon: np.ndarray
    psnr: float
    psnr_report: float
    ssim: float
    params: int
    train_seconds: float
    steps: int
    precision: str = ""     # what the configured precision resolved to on this machine (fp32 or bf16)


def predict_image(model: nn.Module, height: int, width: int, device: torch.device, chunk: int = 65536) -> np.ndarray:
    coords = pixel_coordinates(height, width)
    out = []
    with torch.no_grad():
        for start in range(0, coords.shape[0], chunk):
            out.append(model(coords[start:start + chunk].to(device)).float().cpu())
    return torch.cat(out).reshape(height, width, 3).numpy()


def fit_image(image: np.ndarray, model_cfg: Fit2DModelConfig, train_cfg: Fit2DTrainConfig, *, seed: int,
              device: torch.device, log_dir: str | Path | None = None, resume_dir: str | Path | None = None,
              progress: bool = True) -> Fit2DResult:
    """Train an :class:`ImageField` on every pixel of ``image`` for ``train_cfg.epochs`` epochs of shuffled batches.

    With ``resume_dir`` the run checkpoints after every epoch there and, when killed, resumes from the last epoch.
    """
    if image.ndim != 3 or image.shape[-1] != 3:
        raise ValueError(f"image: expected (H, W, 3), got shape {image.shape}")
    height, width = image.shape[:2]
    generator = seed_everything(seed)
    model = ImageField(model_cfg).to(device)
    optimizer = make_adam(model.parameters(), train_cfg.lr)
    coords = pixel_coordinates(height, width).to(device)
    target = torch.from_numpy(image).reshape(-1, 3).to(device)
    n_pixels = coords.shape[0]
    steps_per_epoch = math.ceil(n_pixels / train_cfg.batch_size)
    total_steps = steps_per_epoch * train_cfg.epochs
    gamma = (train_cfg.lr_final / train_cfg.lr) ** (1.0 / max(total_steps, 1))
    scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma)

    state = TrainState()
    stateful = {"model": model, "optimizer": optimizer, "scheduler": scheduler}
    store = None
    if resume_dir is not None:
        store = ResumeStore(resume_dir, fingerprint(asdict(model_cfg), asdict(train_cfg), seed, array_digest(image),
                                                  resolve_precision(train_cfg.precision, device)))
        loaded = TrainState.resume(store, stateful, {"pixels": generator})
        if loaded is not None:
            state = loaded[0]
            print(f"resuming from {store.latest} at epoch {state.step}")
    log = RunLog(log_dir, restore=state.log_files) if log_dir else None

    step = state.step * steps_per_epoch
    bar = progress_bar(total_steps, "fit2d", enabled=progress, initial=step, unit="step")
    for epoch in range(state.step, train_cfg.epochs):
        order = torch.randperm(n_pixels, generator=generator).to(device)
        running, count = 0.0, 0
        for start in range(0, n_pixels, train_cfg.batch_size):
            t0 = time.perf_counter()
            idx = order[start:start + train_cfg.batch_size]
            with autocast(device, train_cfg.precision):
                pred = model(coords[idx])
            loss = torch.mean((pred.float() - target[idx]) ** 2)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"fit2d: non-finite loss {loss.item()} at step {step + 1} (epoch {epoch}); "
                                         f"lower ablate2d.train.lr (now {train_cfg.lr})")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            scheduler.step()
            step += 1
            loss_value = loss.item()
            state.train_seconds += time.perf_counter() - t0
            running += loss_value
            count += 1
            if log is not None and (step % train_cfg.log_every == 0 or step == total_steps):
                mean = running / count
                log.log(step, "train", loss=mean, psnr=metrics.mse_to_psnr(mean), lr=scheduler.get_last_lr()[0],
                        train_seconds=state.train_seconds)
                running, count = 0.0, 0
            bar.update(1)
        if store is not None:
            state.step, state.log_files = epoch + 1, log.snapshot() if log is not None else None
            state.save(store, stateful, {"pixels": generator})
    bar.close()

    recon = predict_image(model, height, width, device)
    return Fit2DResult(recon=recon, psnr=metrics.psnr(recon, image), psnr_report=metrics.psnr_report(recon, image),
                       ssim=metrics.ssim(recon, image), params=count_parameters(model),
                       train_seconds=state.train_seconds, steps=total_steps,
                       precision=resolve_precision(train_cfg.precision, device))

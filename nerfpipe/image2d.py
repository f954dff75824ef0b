"""2D fit of one image by a coordinate MLP with positional encoding (report Sec. 2, Table 1)."""
from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import torch
from torch import nn

from . import metrics
from .config import ConfigError, Fit2DModelConfig, Fit2DTrainConfig
from .encoding import PositionalEncoding
from .mlp import MLP, count_parameters
from .tracking import StepLog
from .utils import atomic_torch_save, autocast, progress_bar, seed_everything


# ------------------------------------------------------------------------------------------------- image I/O

# skimage.data images that ship inside the wheel (no download); lfw_subset is a stack, not one image.
SKIMAGE_IMAGES = ("astronaut", "binary_blobs", "brick", "camera", "cat", "cell", "checkerboard", "chelsea", "clock",
                  "coffee", "coins", "colorwheel", "grass", "gravel", "horse", "hubble_deep_field",
                  "immunohistochemistry", "logo", "microaneurysms", "moon", "page", "retina", "rocket",
                  "shepp_logan_phantom", "text")


def load_source_image(source: str, size: int) -> np.ndarray:
    """A ``skimage.data`` name or an image path, as float32 RGB in [0, 1], resized (area-averaged) to ``size`` x ``size``."""
    import skimage.data
    from skimage.transform import resize

    path = Path(source)
    if path.suffix and path.is_file():
        img = iio.imread(path)
    elif path.suffix:
        raise ConfigError(f"data.image: file {source!r} not found (give a skimage.data name or an existing image path)")
    elif source in SKIMAGE_IMAGES:
        img = getattr(skimage.data, source)()
    else:
        raise ConfigError(f"data.image: {source!r} is neither an image file nor a skimage.data image; "
                          f"allowed names: {', '.join(SKIMAGE_IMAGES)}")
    img = np.asarray(img)
    if img.ndim == 2:
        img = np.stack([img] * 3, axis=-1)
    if img.ndim != 3 or img.shape[-1] not in (3, 4):
        raise ValueError(f"data.image {source!r}: expected an (H, W), (H, W, 3) or (H, W, 4) image, got shape {img.shape}")
    if img.dtype == np.uint8:
        img = img.astype(np.float32) / 255.0
    elif img.dtype == np.uint16:
        img = img.astype(np.float32) / 65535.0
    else:
        img = img.astype(np.float32)
    if img.shape[-1] == 4:  # composite on white, like the NeRF data
        img = img[..., :3] * img[..., 3:] + (1.0 - img[..., 3:])
    img = _center_square(img)
    out = resize(img, (size, size), order=1, anti_aliasing=True, preserve_range=True)
    return np.clip(out, 0.0, 1.0).astype(np.float32)


def _center_square(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    s = min(h, w)
    top, left = (h - s) // 2, (w - s) // 2
    return img[top:top + s, left:left + s]


def save_image(path: str | Path, img: np.ndarray) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, to_uint8(img))


def to_uint8(img: np.ndarray) -> np.ndarray:
    return (np.clip(np.asarray(img, dtype=np.float32), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def read_image(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: image not found (run the prepare_image stage first)")
    img = np.asarray(iio.imread(path))
    if img.ndim != 3 or img.shape[-1] != 3 or img.dtype != np.uint8:
        raise ValueError(f"{path}: expected an 8-bit RGB image, got shape {img.shape} dtype {img.dtype}")
    return img.astype(np.float32) / 255.0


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
        self.encoding = PositionalEncoding(2, cfg.freqs if cfg.pe else None)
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


def fingerprint(*parts) -> str:
    """A stable hash of configs, so a checkpoint is only resumed by the run it belongs to."""
    blob = json.dumps([asdict(p) if hasattr(p, "__dataclass_fields__") else p for p in parts], sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def predict_image(model: nn.Module, height: int, width: int, device: torch.device, chunk: int = 65536) -> np.ndarray:
    coords = pixel_coordinates(height, width)
    out = []
    with torch.no_grad():
        for start in range(0, coords.shape[0], chunk):
            out.append(model(coords[start:start + chunk].to(device)).float().cpu())
    return torch.cat(out).reshape(height, width, 3).numpy()


def fit_image(image: np.ndarray, model_cfg: Fit2DModelConfig, train_cfg: Fit2DTrainConfig, *,
              device: torch.device, log_path: str | Path | None = None, checkpoint_path: str | Path | None = None,
              progress: bool = True) -> Fit2DResult:
    """Train an :class:`ImageField` on every pixel of ``image`` for ``train_cfg.epochs`` epochs.

    With ``checkpoint_path`` the run saves after every epoch and, when killed, resumes from the last epoch.
    """
    if image.ndim != 3 or image.shape[-1] != 3:
        raise ValueError(f"image: expected (H, W, 3), got shape {image.shape}")
    height, width = image.shape[:2]
    generator = seed_everything(train_cfg.seed)
    model = ImageField(model_cfg).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=train_cfg.lr)
    coords = pixel_coordinates(height, width).to(device)
    target = torch.from_numpy(image).reshape(-1, 3).to(device)
    n_pixels = coords.shape[0]
    steps_per_epoch = math.ceil(n_pixels / train_cfg.batch_size)
    total_steps = steps_per_epoch * train_cfg.epochs
    gamma = (train_cfg.lr_final / train_cfg.lr) ** (1.0 / max(total_steps, 1))
    scheduler = torch.optim.lr_scheduler.ExponentialLR(optimizer, gamma)

    start_epoch, seconds_before = 0, 0.0
    key = fingerprint(model_cfg, train_cfg, list(image.shape), float(image.sum()))
    ckpt = Path(checkpoint_path) if checkpoint_path else None
    if ckpt is not None and ckpt.is_file():
        state = torch.load(ckpt, map_location=device, weights_only=False)
        if state.get("fingerprint") == key:
            model.load_state_dict(state["model"])
            optimizer.load_state_dict(state["optimizer"])
            scheduler.load_state_dict(state["scheduler"])
            generator.set_state(state["generator"])
            torch.set_rng_state(state["torch_rng"])
            start_epoch, seconds_before = state["epoch"], state["seconds"]
    log = StepLog(log_path, ["loss", "psnr", "lr"], resume_from_step=start_epoch * steps_per_epoch) if log_path else None

    step = start_epoch * steps_per_epoch
    t0 = time.perf_counter()
    bar = progress_bar(total_steps, "fit2d", enabled=progress, initial=step, unit="step")
    for epoch in range(start_epoch, train_cfg.epochs):
        order = torch.randperm(n_pixels, generator=generator).to(device)
        running, count = 0.0, 0
        for start in range(0, n_pixels, train_cfg.batch_size):
            idx = order[start:start + train_cfg.batch_size]
            with autocast(device, train_cfg.precision):
                pred = model(coords[idx])
            loss = torch.mean((pred.float() - target[idx]) ** 2)
            if not torch.isfinite(loss):
                raise FloatingPointError(f"fit2d: non-finite loss {loss.item()} at step {step} (epoch {epoch}); "
                                         f"lower ablate2d.train.lr (now {train_cfg.lr})")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            scheduler.step()
            step += 1
            running += loss.item()
            count += 1
            if log is not None and (step % train_cfg.log_every == 0 or step == total_steps):
                mean = running / count
                log.log(step, loss=mean, psnr=metrics.mse_to_psnr(mean), lr=scheduler.get_last_lr()[0])
                running, count = 0.0, 0
            bar.update(1)
        if ckpt is not None:
            atomic_torch_save({"fingerprint": key, "epoch": epoch + 1, "model": model.state_dict(),
                               "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(),
                               "generator": generator.get_state(), "torch_rng": torch.get_rng_state(),
                               "seconds": seconds_before + time.perf_counter() - t0}, ckpt)
    bar.close()
    train_seconds = seconds_before + time.perf_counter() - t0

    recon = predict_image(model, height, width, device)
    return Fit2DResult(recon=recon, psnr=metrics.psnr(recon, image), psnr_report=metrics.psnr_report(recon, image),
                       ssim=metrics.ssim(recon, image), params=count_parameters(model),
                       train_seconds=train_seconds, steps=total_steps)

"""Which training pixels (rays) each batch trains on, and the registry of the samplers fine-tuning compares.

:class:`RayBank` holds every training pixel as a ray. The pixel samplers draw a batch of indices into it:

- ``uniform``: every pixel of every frame equally likely (NeRF, and nerfpipe's default).
- ``one_frame``: all rays of a batch from one random frame (the official D-NeRF code).
- ``mse``: rays drawn in proportion to per-pixel weights (report Sec. 5: block MSE ** exponent).
- ``delta``: a fraction ``mix`` of every batch from inside a moving-region mask, the rest from outside it
  (report Sec. 6: 50 / 50), so every region stays covered.

``uniform_fraction`` (guided samplers): that share of every batch is drawn uniformly first, as instant-ngp draws
half of its error-map rays uniformly. A weight map that is all zero or not finite, and a mask that is empty or
full, cannot guide anything: the sampler falls back to uniform and says so in ``fallback``.

A new sampler is one class plus one :class:`SamplerKind` entry in :data:`SAMPLERS` (its knobs, the weight map it
draws from, how to build it) and its ``finetune_<name>`` stage in dvc.yaml (docs/ARCHITECTURE.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import torch

from nerfpipe.core.params import spec
from nerfpipe.nerf.cameras import frame_rays


@dataclass
class RayBank:
    """Every training pixel as a ray: origins, directions, colours, frame index and (dynamic) time; P = N*H*W in
    frame-major, row-major order (pixel p is frame p // (H*W), row (p % (H*W)) // W, column p % W)."""
    rays_o: torch.Tensor    # (P, 3)
    rays_d: torch.Tensor    # (P, 3)
    rgb: torch.Tensor       # (P, 3) on the scene's background
    alpha: torch.Tensor | None  # (P,) opacity of the pixel (1 where the images had no alpha channel); kept only
                                # where a run recomposites its targets (a random training background)
    frame: torch.Tensor     # (P,) long
    times: torch.Tensor | None  # (P, 1)
    n_frames: int
    height: int
    width: int

    @property
    def n_pixels(self) -> int:
        return int(self.rays_o.shape[0])

    @classmethod
    def from_scene(cls, data, device: torch.device, with_alpha: bool = False) -> "RayBank":
        """Every pixel of a scene split (``data.loader.SceneData``: images, poses, focal, times), and with
        ``with_alpha`` each pixel's opacity."""
        o, d = frame_rays(data.poses, data.H, data.W, data.focal, device)
        n, h, w = len(data), data.H, data.W
        frame = torch.arange(n, device=device).repeat_interleave(h * w)
        times = None
        if data.times is not None:
            times = torch.from_numpy(np.asarray(data.times, np.float32)).to(device).repeat_interleave(h * w)[:, None]
        rgb = torch.from_numpy(data.images).to(device).reshape(-1, 3)
        alpha = torch.from_numpy(data.alpha).to(device).reshape(-1) if with_alpha else None
        return cls(o.reshape(-1, 3), d.reshape(-1, 3), rgb, alpha, frame, times, n, h, w)


class PixelSampler:
    """Uniform over all pixels; subclasses guide the draw. ``sample()`` -> (batch,) long indices on the bank's
    device; the generator is a CPU ``torch.Generator`` (so draws are identical on CPU and GPU)."""

    kind = "uniform"

    def __init__(self, n_pixels: int, batch: int, generator: torch.Generator, device: torch.device | str = "cpu"):
        if batch < 1:
            raise ValueError(f"batch must be >= 1, got {batch}")
        self.n_pixels, self.batch, self.generator, self.device = int(n_pixels), int(batch), generator, device
        self.fallback: str | None = None

    def _uniform(self, k: int) -> torch.Tensor:
        return torch.randint(self.n_pixels, (k,), generator=self.generator)

    def _draw(self) -> torch.Tensor:
        return self._uniform(self.batch)

    def sample(self) -> torch.Tensor:
        return self._draw().to(self.device)

    def describe(self) -> dict:
        return {"pixel_sampler": self.kind, "fallback": self.fallback}

    def state(self) -> dict:
        """What a resume checkpoint must carry beyond the generator (a refreshed weight map)."""
        return {}

    def restore(self, state: dict) -> None:
        pass


class OneFrameSampler(PixelSampler):
    kind = "one_frame"

    def __init__(self, n_frames: int, pixels_per_frame: int, batch: int, generator: torch.Generator,
                 device: torch.device | str = "cpu"):
        super().__init__(n_frames * pixels_per_frame, batch, generator, device)
        self.n_frames, self.pixels_per_frame = n_frames, pixels_per_frame

    def _draw(self) -> torch.Tensor:
        frame = int(torch.randint(self.n_frames, (1,), generator=self.generator))
        return frame * self.pixels_per_frame + torch.randint(self.pixels_per_frame, (self.batch,),
                                                             generator=self.generator)


class TimeCurriculumSampler(PixelSampler):
    """The official D-NeRF code's time curriculum (``precrop_iters_time``): for the first ``steps`` batches, pixels
    come only from the first max(3, step / steps * N) frames in time order (the frames the deformation can reach
    from t = 0 so far), then from all; each batch from one frame as there, or uniformly over those frames."""

    kind = "time_curriculum"

    def __init__(self, frame_times: torch.Tensor | np.ndarray, pixels_per_frame: int, batch: int, steps: int,
                 generator: torch.Generator, device: torch.device | str = "cpu", one_frame: bool = False):
        order = torch.argsort(torch.as_tensor(np.asarray(frame_times, np.float64)), stable=True)
        super().__init__(len(order) * pixels_per_frame, batch, generator, device)
        if steps < 1:
            raise ValueError(f"the curriculum needs steps >= 1, got {steps}")
        self.order, self.n_frames, self.pixels_per_frame = order, len(order), pixels_per_frame
        self.steps, self.one_frame, self.step = steps, one_frame, 0

    def frames_open(self) -> int:
        """How many frames (from t = 0) the next batch may draw from."""
        if self.step >= self.steps:
            return self.n_frames
        return min(self.n_frames, max(3, int(self.step / self.steps * self.n_frames)))

    def _draw(self) -> torch.Tensor:
        k = self.frames_open()
        self.step += 1
        if self.one_frame:
            rank = torch.randint(k, (1,), generator=self.generator).expand(self.batch)
        else:
            rank = torch.randint(k, (self.batch,), generator=self.generator)
        return self.order[rank] * self.pixels_per_frame + torch.randint(self.pixels_per_frame, (self.batch,),
                                                                        generator=self.generator)

    def describe(self) -> dict:
        return {**super().describe(), "curriculum_steps": self.steps}

    def state(self) -> dict:
        return {"step": self.step}

    def restore(self, state: dict) -> None:
        self.step = int(state.get("step", 0))


def _split(batch: int, uniform_fraction: float) -> tuple[int, int]:
    if not 0.0 <= uniform_fraction <= 1.0:
        raise ValueError(f"uniform_fraction must be in [0, 1], got {uniform_fraction}")
    n_uniform = int(round(uniform_fraction * batch))
    return n_uniform, batch - n_uniform


class WeightedSampler(PixelSampler):
    """Pixels drawn in proportion to ``weights`` (P,), by inverse CDF (float64, so a million pixels keep their
    individual probabilities)."""

    kind = "mse"

    def __init__(self, weights: torch.Tensor | np.ndarray, batch: int, generator: torch.Generator, *,
                 uniform_fraction: float = 0.0, device: torch.device | str = "cpu"):
        weights = torch.as_tensor(weights).detach().double().cpu().reshape(-1)
        super().__init__(weights.numel(), batch, generator, device)
        self.n_uniform, self.n_guided = _split(batch, uniform_fraction)
        self.refreshed = False
        self.set_weights(weights)

    def refresh(self, weights: torch.Tensor | np.ndarray) -> None:
        """A new weight map during fine-tuning (the resume checkpoint then carries it)."""
        self.set_weights(weights)
        self.refreshed = True

    def state(self) -> dict:
        if not self.refreshed:
            return {}
        return {"weights": self.probabilities_guided().float()}

    def restore(self, state: dict) -> None:
        if "weights" in state:
            self.refresh(state["weights"])

    def probabilities_guided(self) -> torch.Tensor:
        if self.cdf is None:
            return torch.zeros(self.n_pixels, dtype=torch.float64)
        return torch.diff(self.cdf, prepend=torch.zeros(1, dtype=torch.float64))

    def set_weights(self, weights: torch.Tensor | np.ndarray) -> None:
        """Replace the weight map; a map that cannot guide falls back to uniform (``fallback`` says why)."""
        w = torch.as_tensor(weights).detach().double().cpu().reshape(-1)
        if w.numel() != self.n_pixels:
            raise ValueError(f"weights: expected {self.n_pixels} values, one per training pixel, got {w.numel()}")
        self.cdf = None
        if not bool(torch.isfinite(w).all()):
            self.fallback = "weights not finite: uniform"
        elif bool((w < 0).any()):
            self.fallback = "negative weights: uniform"
        elif float(w.sum()) <= 0.0:
            self.fallback = "all weights zero: uniform"
        else:
            self.fallback = None
            cdf = torch.cumsum(w, 0)
            self.cdf = cdf / cdf[-1]

    def probabilities(self) -> torch.Tensor:
        """The probability of drawing each pixel in one draw (float64), the uniform share included."""
        uniform = torch.full((self.n_pixels,), 1.0 / self.n_pixels, dtype=torch.float64)
        if self.cdf is None:
            return uniform
        share = self.n_uniform / self.batch
        return share * uniform + (1 - share) * self.probabilities_guided()

    def _draw(self) -> torch.Tensor:
        if self.cdf is None:
            return self._uniform(self.batch)
        u = torch.rand(self.n_guided, generator=self.generator, dtype=torch.float64)
        guided = torch.searchsorted(self.cdf, u, right=True).clamp(max=self.n_pixels - 1)
        return torch.cat([self._uniform(self.n_uniform), guided])


class MaskSampler(PixelSampler):
    """``mix`` of every (guided part of a) batch drawn uniformly from the pixels inside ``mask`` (P,) bool, the
    rest uniformly from the pixels outside it."""

    kind = "delta"

    def __init__(self, mask: torch.Tensor | np.ndarray, batch: int, generator: torch.Generator, *, mix: float = 0.5,
                 uniform_fraction: float = 0.0, device: torch.device | str = "cpu"):
        mask = torch.as_tensor(mask).detach().bool().cpu().reshape(-1)
        super().__init__(mask.numel(), batch, generator, device)
        if not 0.0 <= mix <= 1.0:
            raise ValueError(f"mix must be in [0, 1], got {mix}")
        self.n_uniform, guided = _split(batch, uniform_fraction)
        self.n_inside = int(round(mix * guided))
        self.n_outside = guided - self.n_inside
        self.inside = torch.nonzero(mask).reshape(-1)
        self.outside = torch.nonzero(~mask).reshape(-1)
        if self.inside.numel() == 0:
            self.fallback = "mask empty: uniform"
        elif self.outside.numel() == 0:
            self.fallback = "mask covers every pixel: uniform"
        self.mix = mix

    def _pick(self, pool: torch.Tensor, k: int) -> torch.Tensor:
        return pool[torch.randint(pool.numel(), (k,), generator=self.generator)]

    def _draw(self) -> torch.Tensor:
        if self.fallback is not None:
            return self._uniform(self.batch)
        return torch.cat([self._uniform(self.n_uniform), self._pick(self.inside, self.n_inside),
                          self._pick(self.outside, self.n_outside)])

    def describe(self) -> dict:
        return {**super().describe(), "mask_fraction": self.inside.numel() / max(self.n_pixels, 1)}


# ------------------------------------------------------------------------------------------------- the registry

@dataclass(frozen=True)
class NoKnobs:
    """A sampler without knobs of its own (``finetune.<name>`` lists only its ``models``)."""


@dataclass(frozen=True)
class MSEKnobs:
    """``uniform_fraction``: that share of every batch drawn uniformly (instant-ngp: 1/2; the report: 0).
    ``refresh_every``: rebuild the map from the current model every that many steps (0: the report's one map)."""
    uniform_fraction: float = spec(0.0, lo=0.0, hi=1.0)
    refresh_every: int = spec(0, lo=0)


@dataclass(frozen=True)
class DeltaKnobs:
    """``mix``: the share of every (guided part of a) batch drawn inside the mask (the report: 0.5)."""
    mix: float = spec(0.5, lo=0.0, hi=1.0)
    uniform_fraction: float = spec(0.0, lo=0.0, hi=1.0)


@dataclass(frozen=True)
class SamplerKind:
    """One pixel sampler of the fine-tuning comparison: its knobs (``finetune.<name>`` beside ``models``), the weight
    map it draws from (a kind of ``weightmaps``, whose stage writes ``<array>.npy`` per seed) and the arrays of that
    map it reads, and how to build it from the ray bank, the batch size, the generator, its knobs and those arrays."""
    name: str
    knobs: type
    weight_map: str | None
    arrays: tuple[str, ...]
    build: Callable[[RayBank, int, torch.Generator, Any, Mapping[str, np.ndarray]], PixelSampler]


SAMPLERS: dict[str, SamplerKind] = {k.name: k for k in (
    SamplerKind("uniform", NoKnobs, None, (),
                lambda bank, batch, gen, knobs, maps: PixelSampler(bank.n_pixels, batch, gen, bank.rays_o.device)),
    SamplerKind("mse", MSEKnobs, "mse", ("weights",),
                lambda bank, batch, gen, knobs, maps: WeightedSampler(
                    maps["weights"], batch, gen, uniform_fraction=knobs.uniform_fraction, device=bank.rays_o.device)),
    SamplerKind("delta", DeltaKnobs, "delta", ("mask",),
                lambda bank, batch, gen, knobs, maps: MaskSampler(
                    maps["mask"], batch, gen, mix=knobs.mix, uniform_fraction=knobs.uniform_fraction,
                    device=bank.rays_o.device)),
)}

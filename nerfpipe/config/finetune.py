"""Configs of the report's guided fine-tuning (Secs. 5-6): the weight maps (``weightmaps.mse``,
``weightmaps.delta``), the fine-tuning runs per pixel sampler (``finetune.uniform|mse|delta``) and their
evaluation (``eval_finetune``)."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

from nerfpipe.config.nerf import check_crop
from nerfpipe.core.params import ConfigError, Precision, load_list, spec
from nerfpipe.image.metrics import perceptual_names
from nerfpipe.nerf.pixel_samplers import SAMPLERS

ThresholdMethod = Literal["otsu", "quantile", "absolute"]


def load_start_seeds(params) -> tuple[int, ...]:
    """``finetune.start_seeds``: the pretrained seeds that the fine-tuning runs continue, each guided by its own
    weight maps; ``finetune.seeds`` are each start's runs' own seeds (their pixel draws and point jitter)."""
    return load_list("finetune.start_seeds", params, int)      # check_params: each one a seed of pretrain.seeds


@dataclass(frozen=True)
class MSEMapConfig:
    """Sec. 5: render the pretrained ``model`` on every training frame, MSE per ``patch`` x ``patch`` block,
    weight = block MSE ** ``exponent`` (the report: 10 and 0.4)."""
    model: str = "dnerf"
    patch: int = spec(10, lo=1, hi=4096)
    exponent: float = spec(0.4, lo=0.0, hi=100.0)
    precision: Precision = "auto"
    chunk: int = spec(8192, lo=64, hi=1 << 22)


@dataclass(frozen=True)
class ThresholdConfig:
    """How the delta map becomes a moving-region mask: Otsu's threshold (``value`` unused), the ``value``
    quantile of the map (0 < value < 1), or the ``value`` itself (>= 0)."""
    method: ThresholdMethod = "otsu"
    value: float = 0.0

    def validate(self, path: str) -> None:
        if self.method == "quantile" and not 0 < self.value < 1:
            raise ConfigError(f"{path}.value: got {self.value!r}, a quantile must lie in (0, 1)")
        if self.method == "absolute" and self.value < 0:
            raise ConfigError(f"{path}.value: got {self.value!r}, an absolute threshold must be >= 0")


@dataclass(frozen=True)
class MaskVariant:
    """A moving-region mask: the map it thresholds (``sum``: the report's plain sum of |dx| along the ray;
    ``render``: |dx| weighted by the render weights; ``occupancy``: how much the occupancy at the visible surface
    changes over time, render-weighted; ``colour``: the colour variance over time; ``colour_deviation``: the training colour's
    distance from the renders' median over time), whether the threshold is chosen over the frames after t = 0 only
    (frame 0's mask is then empty: nothing has moved yet), whether each frame's map is first divided by its own
    maximum, whether only the rays that hit matter count (the map divided by the ray's opacity, the threshold over
    those rays: the empty background cannot be the lower class), and whether each frame's median over those rays
    is first subtracted (the frame's static surface sets the floor: a deformation that drifts the whole scene a
    little at some time raises that frame's floor, not its mask)."""
    source: str
    after_t0: bool = False
    per_frame: bool = False
    hits_only: bool = False
    frame_floor: bool = False
    summary: str = ""


# the moving-region masks the delta stage scores (nerfpipe.guided.weightmaps computes them)
MASK_VARIANTS: dict[str, MaskVariant] = {
    "report": MaskVariant("sum", summary="the report's: the sum of |dx| along each ray, one threshold over all frames"),
    "render": MaskVariant("render", summary="|dx| weighted by the render weights (the visible surface's motion)"),
    "render_after_t0": MaskVariant("render", after_t0=True,
                                   summary="render-weighted |dx|, the threshold over the frames after t = 0"),
    "render_per_frame": MaskVariant("render", after_t0=True, per_frame=True,
                                    summary="render-weighted |dx| over each frame's maximum, frames after t = 0"),
    "occupancy": MaskVariant("occupancy", summary="render-weighted change of the occupancy over time (mean "
                             "|alpha(x, s) - alpha(x, t)| over occupancy_times times s), one threshold over all rays"),
    "occupancy_on_hits": MaskVariant("occupancy", hits_only=True, summary="the change of the occupancy over time at "
                                     "the surface, over the rays that hit matter"),
    "occupancy_above_floor": MaskVariant("occupancy", hits_only=True, frame_floor=True,
                                         summary="the change of the occupancy over time at the surface above its "
                                         "frame's median, over the rays that hit matter"),
    "colour": MaskVariant("colour", summary="the colour variance over time of the model's renders along each ray"),
    "colour_deviation": MaskVariant("colour_deviation", summary="the distance of each training pixel from the median "
                                    "of the model's renders of its ray over time"),
}


@dataclass(frozen=True)
class DeltaMapConfig:
    """Sec. 6: the moving-region mask the delta sampler draws from, ``mask`` (a key of :data:`MASK_VARIANTS`), and
    the ``variants`` scored beside it against the true motion. The |dx| maps come from the pretrained D-NeRF
    ``model``'s deformation at ``n_samples`` equally spaced points of each training ray (the occupancy change
    compares its occupancy there with that at ``occupancy_times`` times evenly spaced over [0, 1]); the colour variance from
    ``colour_model``'s renders at ``colour_times`` times evenly spaced over [0, 1]."""
    model: str = "dnerf"
    mask: str = spec("render_after_t0", choices=tuple(MASK_VARIANTS))
    variants: tuple[str, ...] = spec(tuple(MASK_VARIANTS), choices=tuple(MASK_VARIANTS))
    n_samples: int = spec(64, lo=1, hi=4096)
    colour_model: str = "tnerf"
    occupancy_times: int = spec(6, lo=2, hi=256)
    colour_times: int = spec(8, lo=2, hi=256)
    threshold: ThresholdConfig = spec(default_factory=ThresholdConfig)
    precision: Precision = "auto"
    chunk: int = spec(4096, lo=64, hi=1 << 22)
    # the maps are computed on the training frames loaded at this width, each value then standing for its block
    # of full-size pixels (0: every pixel); a divisor of data.dynamic.resolution
    resolution: int = spec(0, lo=0, hi=100_000)

    def validate(self, path: str) -> None:
        if self.mask not in self.variants:
            raise ConfigError(f"{path}.mask: {self.mask!r} is not among {path}.variants {list(self.variants)}; "
                              f"the mask the sampler uses is scored with the others")


def map_factor(delta: DeltaMapConfig, frames_width: int) -> int:
    """How many full-size pixels a delta-map value stands for along each axis: 1, or the training frames' width
    (``data.dynamic.resolution``) over ``delta.resolution``, which must divide it."""
    if not delta.resolution:
        return 1
    if delta.resolution > frames_width or frames_width % delta.resolution:
        raise ConfigError(f"weightmaps.delta.resolution: {delta.resolution} does not divide data.dynamic.resolution "
                          f"{frames_width}; allowed: 0 (every pixel) or a divisor of {frames_width}")
    return frames_width // delta.resolution


@dataclass(frozen=True)
class FinetuneTrainConfig:
    """Shared by every fine-tuning run, so the comparison is fair: rays per step, learning rate (decaying from ``lr``
    at the pretrained step to ``lr_final`` at the last evaluation), precision and the grid updates."""
    batch_rays: int = spec(1024, lo=1, hi=1 << 20)
    lr: float = spec(4e-4, lo=0.0, lo_open=True, hi=1.0)
    lr_final: float = spec(1e-4, lo=0.0, lo_open=True, hi=1.0)
    precision: Precision = "auto"
    log_every: int = spec(25, lo=1)
    checkpoint_every: int = spec(250, lo=1)
    chunk: int = spec(8192, lo=64, hi=1 << 22)
    grid_update_every: int = spec(16, lo=1)


def sampler_knobs(sampler: str) -> tuple[str, ...]:
    """The keys of ``finetune.<sampler>`` beside ``models``: its registry entry's knobs."""
    return tuple(f.name for f in dataclasses.fields(SAMPLERS[sampler].knobs))


def check_eval_at(eval_at: tuple[float, ...], key_path: str) -> None:
    """Multiples of the pretraining steps: after the pretrained step (> 1) and strictly increasing."""
    if not eval_at:
        raise ConfigError(f"{key_path}: empty; give at least one multiple of pretrain.train.steps")
    if eval_at[0] <= 1.0:
        raise ConfigError(f"{key_path}: {list(eval_at)}: every entry must exceed 1.0 (evaluations come after the "
                          f"pretrained step)")
    if any(b <= a for a, b in zip(eval_at, eval_at[1:])):
        raise ConfigError(f"{key_path}: {list(eval_at)} is not strictly increasing")


def eval_steps(eval_at: tuple[float, ...], pretrain_steps: int, key_path: str = "finetune.eval_at") -> tuple[int, ...]:
    """The absolute steps of the evaluations; distinct integers after the pretrained step."""
    check_eval_at(eval_at, key_path)
    steps = tuple(int(round(m * pretrain_steps)) for m in eval_at)
    if steps[0] <= pretrain_steps or any(b <= a for a, b in zip(steps, steps[1:])):
        raise ConfigError(f"{key_path}: {list(eval_at)} x pretrain.train.steps {pretrain_steps} gives steps "
                          f"{list(steps)}; they must be distinct and after step {pretrain_steps}")
    return steps


@dataclass(frozen=True)
class EvalFinetuneConfig:
    """``eval_finetune``: how the model each fine-tuning run kept at every evaluation step is scored (precision,
    chunk, all test frames or ``max_views`` spread over the split; the perceptual metrics beside PSNR / SSIM), the test frame of
    the figures, and the side of the square around the moving part (figures and ``*_moving`` metrics). Real data
    have no motion masks: ``region`` (row, column as fractions of the frame) centres that square on the part that
    moves, and its pixels stand in for the moving ones; empty, the square sits on the frame's centre and no
    ``*_moving`` metric is scored. None of it retrains a fine-tuning run."""
    precision: Precision = "auto"
    chunk: int = spec(8192, lo=64, hi=1 << 22)
    max_views: int = spec(0, lo=0)
    frame: int = spec(0, lo=0)
    crop: int = spec(48, lo=8, hi=4096)
    perceptual: tuple[str, ...] = spec((), choices=perceptual_names)
    region: tuple[float, ...] = ()

    def validate(self, path: str) -> None:
        check_crop(self.perceptual, self.crop, path)
        if self.region and (len(self.region) != 2 or not all(0.0 <= v <= 1.0 for v in self.region)):
            raise ConfigError(f"{path}.region: got {list(self.region)}; give [] or [row, column], each a fraction "
                              "of the frame in [0, 1]")

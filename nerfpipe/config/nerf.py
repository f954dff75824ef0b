"""Configs of the NeRF stages: a field (network) with its point sampling, training, and evaluation
(``train_static``, ``pretrain``, ``eval_static``, ``eval_pretrain``)."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal, Mapping

from nerfpipe.config.scenes import EVAL_LOAD_KEYS, TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import ConfigError, Precision, build, load_list, load_section, member_names, section, spec
from nerfpipe.image.metrics import METRICS, perceptual_names
from nerfpipe.nerf.fields import FIELDS, field_kinds
from nerfpipe.nerf.fields.nerf import SigmaActivation

PointSampler = Literal["hierarchical", "occupancy"]
# dnerf's deformation head: "uniform" is torch's default Linear init (as the official D-NeRF code), so at the start
# every frame sees the canonical field through a different random warp; "zero" starts it at dx = 0 for every t (a
# static NeRF) and lets the motion be learned (measured: README, "Results").
DeformHeadInit = Literal["uniform", "zero"]
AUTO = "auto"    # a member `{model: auto}` trains the capacity stage's choice for its scene (runs/capacity/<group>.json)
# hierarchical's stratified coarse samples: "linspace" is nerf-pytorch / D-NeRF (bins centred on
# linspace(near, far, N), half-width end bins when perturbed); "equal" is N equal bins with a sample in each.
StratifiedBins = Literal["linspace", "equal"]
# the background a training ray is composited on: the scene's (white or black, as its images) or a random colour per
# ray (as instant-ngp and nerfacc's examples train on Blender data), which makes empty space transparent rather than
# a background-coloured fog
TrainBackground = Literal["scene", "random"]


def _check_skips(skips: tuple[int, ...], depth: int, key_path: str) -> None:
    bad = [s for s in skips if not 0 <= s < depth - 1]
    if bad:
        raise ConfigError(f"{key_path}: {bad} out of range; a skip after layer s (0-based) feeds layer s + 1, "
                          f"so allowed: 0 .. {depth - 2} for depth {depth} (NeRF: depth 8, skips [4])")


@dataclass(frozen=True)
class FieldConfig:
    """One NeRF model: the field (network) and how points are sampled along its rays. The report's 5D NeRF is
    ``depth: 8, width: 256, skips: [4], xyz_freqs: 10, dir_freqs: 4, point_sampler: hierarchical, n_coarse: 64,
    n_fine: 128, fine_network: true``. Keys defaulting to None do not apply to every field kind."""
    field: str = spec("nerf5d", choices=lambda: tuple(FIELDS))     # the field registry (nerfpipe.nerf.fields)
    depth: int = spec(8, lo=1, hi=16)
    width: int = spec(256, lo=4, hi=2048)
    skips: tuple[int, ...] = spec((4,), lo=0, hi=15)   # the input joins the output of these layers (NeRF: 4)
    xyz_freqs: int = spec(10, lo=0, hi=16)       # ignored by nerf5d_nope (raw xyz)
    dir_freqs: int = spec(4, lo=0, hi=16)        # ignored by nerf3d / nerf5d_nope
    # the NeRF kinds' density activation: relu (NeRF's) or softplus (mip-NeRF's; never a zero gradient, so a field
    # cannot die to an empty scene); the planes kinds keep their truncated exp
    sigma_activation: SigmaActivation = "relu"
    time_freqs: int | None = spec(None, lo=0, hi=16)    # tnerf: PE(t) into the trunk; dnerf: PE(t) of the deformation
    deform_depth: int | None = spec(None, lo=1, hi=16)  # dnerf: the deformation MLP
    deform_width: int | None = spec(None, lo=4, hi=2048)
    deform_skips: tuple[int, ...] | None = spec(None, lo=0, hi=15)   # joins PE(x) only, as D-NeRF's code
    deform_xyz_freqs: int | None = spec(None, lo=0, hi=16)           # dnerf: PE(x) of the deformation (D-NeRF: 10)
    deform_l1: float | None = spec(None, lo=0.0, hi=100.0)            # dnerf: weight of mean |dx|_1 in the loss
    deform_head_init: DeformHeadInit | None = None                    # dnerf: the deformation's output layer
    # planes: texels per side of its xy / xz / yz feature planes, one scale each, and features per plane and scale;
    # its depth x width is the colour MLP (nerfpipe/fields/planes.py), and it ignores xyz_freqs
    plane_resolutions: tuple[int, ...] | None = spec(None, lo=2, hi=2048)
    plane_channels: int | None = spec(None, lo=1, hi=256)
    # kplanes / planes_deform: texels along t of the space-time planes (xt, yt, zt; every scale) and the weights of
    # K-Planes' regularisers: total variation of the space planes, second difference in t of the space-time planes,
    # and |1 - Q| of the space-time planes (toward "static"); planes_deform: its deformation's space resolutions
    time_resolution: int | None = spec(None, lo=3, hi=1024)
    tv_weight: float | None = spec(None, lo=0.0, hi=100.0)
    time_smooth_weight: float | None = spec(None, lo=0.0, hi=100.0)
    time_l1_weight: float | None = spec(None, lo=0.0, hi=100.0)
    deform_plane_resolutions: tuple[int, ...] | None = spec(None, lo=2, hi=2048)
    # multiplies the stage's train.lr and train.lr_final for this member: a field whose parameters are table entries
    # (planes) learns at several times an MLP's rate
    lr_scale: float = spec(1.0, lo=0.0, lo_open=True, hi=1000.0)
    # hierarchical: NeRF's stratified + importance samples over [near, far]. occupancy: n_coarse stratified samples
    # over the ray's chord through the scene box, of which only those in occupied grid cells reach the network.
    point_sampler: PointSampler = "hierarchical"
    n_coarse: int = spec(64, lo=2, hi=1024)      # stratified samples per ray
    n_fine: int = spec(0, lo=0, hi=1024)         # hierarchical (importance) samples per ray; 0 = coarse only
    fine_network: bool = False                   # a separate fine network (NeRF) or the coarse one reused
    stratified: StratifiedBins = "linspace"      # hierarchical only
    scene_bound: float = spec(1.5, lo=0.0, lo_open=True, hi=100.0)   # occupancy: the box [-b, b]^3 holding the scene
    grid_resolution: int = spec(64, lo=2, hi=512)                    # occupancy: cells per box side
    grid_threshold: float = spec(0.01, lo=0.0, hi=0.99)              # occupancy: a cell is kept above this opacity
    grid_decay: float = spec(0.8, lo=0.0, hi=1.0)                    # occupancy: running max decays by this per update
    grid_update_fraction: float = spec(1.0, lo=0.0, lo_open=True, hi=1.0)   # occupancy: share of cells re-estimated

    @property
    def dynamic(self) -> bool:
        return FIELDS[self.field].family == "dynamic"

    def validate(self, path: str) -> None:
        if self.fine_network and self.n_fine == 0:
            raise ConfigError(f"{path}.fine_network: true needs n_fine > 0 (got n_fine: 0)")
        if self.point_sampler == "occupancy" and (self.n_fine > 0 or self.fine_network):
            raise ConfigError(f"{path}.point_sampler: 'occupancy' replaces the hierarchical pass; set n_fine: 0 and "
                              f"fine_network: false (got n_fine: {self.n_fine}, fine_network: {self.fine_network})")
        if self.point_sampler == "hierarchical" and self.n_fine > 0 and self.n_coarse < 3:
            raise ConfigError(f"{path}.n_coarse: hierarchical sampling needs >= 3 coarse samples, got {self.n_coarse}")
        _check_skips(self.skips, self.depth, f"{path}.skips")
        if self.skips and "skips" not in FIELDS[self.field].knobs:
            raise ConfigError(f"{path}.skips: field {self.field!r} has no PE(x) trunk to skip into; set skips: [] "
                              f"(got {list(self.skips)})")
        # a knob that defaults to None applies to the kinds whose registry entry reads it, and to no other
        users = {key: tuple(k for k, kind in FIELDS.items() if key in kind.knobs) for key in OPTIONAL_KNOBS}
        for key, fields in users.items():
            value, needed = getattr(self, key), self.field in fields
            if needed and value is None:
                raise ConfigError(f"{path}.{key}: missing; field {self.field!r} needs it")
            if not needed and value is not None:
                names = " and ".join(fields) if len(fields) < 3 else ", ".join(fields[:-1]) + " and " + fields[-1]
                raise ConfigError(f"{path}.{key}: only {names} use it; remove it for field "
                                  f"{self.field!r}")
        if self.field == "dnerf":
            _check_skips(self.deform_skips, self.deform_depth, f"{path}.deform_skips")


# the knobs only some field kinds read (None: "does not apply"); FieldConfig.validate checks them against FIELDS
OPTIONAL_KNOBS = tuple(f.name for f in dataclasses.fields(FieldConfig) if f.default is None)


@dataclass(frozen=True)
class NeRFTrainConfig:
    steps: int = spec(3000, lo=1, hi=10_000_000)
    batch_rays: int = spec(1024, lo=1, hi=1 << 20)
    lr: float = spec(5e-4, lo=0.0, lo_open=True, hi=1.0)
    lr_final: float = spec(5e-5, lo=0.0, lo_open=True, hi=1.0)   # exponential decay reaches this at `steps`
    precision: Precision = "auto"
    log_every: int = spec(25, lo=1)
    eval_every: int = spec(500, lo=1)             # held-out PSNR on `eval_views` val views
    eval_views: int = spec(2, lo=1, hi=1000)
    checkpoint_every: int = spec(250, lo=1)
    chunk: int = spec(8192, lo=64, hi=1 << 22)    # rays per chunk when rendering whole images
    background: TrainBackground = "scene"
    one_time_per_batch: bool = False              # dynamic only: all rays of a batch from one frame (official D-NeRF)
    # dynamic only: for this many steps, batches come from the first step / time_curriculum of the frames in time
    # order (at least 3), as the official D-NeRF code's precrop_iters_time; 0: off
    time_curriculum: int = spec(0, lo=0)
    grid_update_every: int = spec(16, lo=1)       # point_sampler occupancy: re-estimate the grid this often
    collapse_opacity: float = spec(0.01, lo=0.0, hi=1.0)   # mean held-out opacity below this: the field is empty
    # stop a run after this many evaluations in a row found it collapsed (it renders the background only and, with
    # an occupancy grid, queries every sample); 0: train every step regardless
    stop_collapsed_after: int = spec(0, lo=0)


def check_crop(perceptual: tuple[str, ...], crop: int, path: str) -> None:
    """The square around the moving part must be large enough for every perceptual metric scored on it."""
    for name in perceptual:
        if crop < METRICS[name].min_size:
            raise ConfigError(f"{path}.crop: got {crop}, but {name} needs images of at least {METRICS[name].min_size} "
                              f"px; allowed: >= {max(METRICS[n].min_size for n in perceptual)} with perceptual "
                              f"{list(perceptual)}")


@dataclass(frozen=True)
class EvalConfig:
    precision: Precision = "auto"
    chunk: int = spec(8192, lo=64, hi=1 << 22)
    max_views: int = spec(0, lo=0)                # 0 = every test view; N: N spread over the split
    gif_frames: int = spec(24, lo=0, hi=360)      # turntable / time-sweep GIF frames; 0 = none
    gif_resolution: int = spec(100, lo=8, hi=800)
    perceptual: tuple[str, ...] = spec((), choices=perceptual_names)   # beside PSNR / SSIM (the metric registry's)
    crop: int = spec(48, lo=8, hi=4096)           # side of the square around the moving pixels for *_moving

    def validate(self, path: str) -> None:
        check_crop(self.perceptual, self.crop, path)


def check_field_family(cfg: FieldConfig, family: str, key_path: str) -> None:
    if FIELDS[cfg.field].family != family:
        raise ConfigError(f"{key_path}.field: {cfg.field!r} does not fit this stage; allowed here: "
                          + ", ".join(repr(a) for a in field_kinds(family)))


@dataclass(frozen=True)
class MemberRun:
    """What a NeRF training stage reads for one member (variant / model): its field (None for ``{model: auto}``:
    the capacity stage's choice, read when the stage runs), the shared training knobs, and how to load the scene."""
    field: FieldConfig | None
    train: NeRFTrainConfig
    data: SceneLoadConfig


@dataclass(frozen=True)
class GroupEval:
    """What a NeRF evaluation stage reads: the names and seeds of the group's runs, its knobs, the scene loading."""
    names: tuple[str, ...]
    seeds: tuple[int, ...]
    eval: EvalConfig
    data: SceneLoadConfig


@dataclass(frozen=True)
class TrainingGroup:
    """A scene group: its training stage and where that lists its members, its data section, its evaluation stage
    and metrics group, and the family of field kinds it allows."""
    stage: str
    members: str
    data_key: str
    eval_key: str
    metrics: str
    family: str           # the field registry's family of its members' kinds

    def member_key(self, name: str) -> str:
        return f"{self.stage}.{self.members}.{name}"


TRAINING_GROUPS = {"static": TrainingGroup("train_static", "variants", "data.static", "eval_static", "static",
                                           "static"),
                   "dynamic": TrainingGroup("pretrain", "models", "data.dynamic", "eval_pretrain", "pretrain",
                                            "dynamic")}
# Both groups start from these sections; a group's own `train` and `defaults` win, and a member's keys over those.
SHARED_TRAIN, SHARED_FIELD = "nerf.train", "nerf.field"


def field_layers(group: str) -> tuple[str, ...]:
    """The sections a member's field is built over, lowest first."""
    return SHARED_FIELD, f"{TRAINING_GROUPS[group].stage}.defaults"


def group_train(params, group: str) -> NeRFTrainConfig:
    """``<stage>.train`` over ``nerf.train``."""
    return load_section(NeRFTrainConfig, f"{TRAINING_GROUPS[group].stage}.train", params, defaults=(SHARED_TRAIN,))


def member_run(params, group: str, name: str) -> MemberRun:
    """Member ``name`` of a training group over ``<stage>.defaults`` and ``nerf.field``, the group's training knobs
    and the training part of its data section (resolution, background; not the test split)."""
    g = TRAINING_GROUPS[group]
    key = g.member_key(name)
    node = section(params, key)
    if is_auto(node):
        if len(node) != 1:
            raise ConfigError(f"{key}: `model: auto` takes the capacity stage's choice whole; remove "
                              f"{', '.join(k for k in node if k != 'model')}")
        field = None
    else:
        field = load_section(FieldConfig, key, params, defaults=field_layers(group))
        check_field_family(field, g.family, key)
    return MemberRun(field, group_train(params, group),
                     load_section(SceneLoadConfig, g.data_key, params, keys=TRAIN_LOAD_KEYS))


def group_eval(params, group: str) -> GroupEval:
    """The member names and seeds of a training group, its evaluation stage's knobs and the evaluation part of its
    data section (with the test split)."""
    g = TRAINING_GROUPS[group]
    return GroupEval(member_names(f"{g.stage}.{g.members}", params), load_list(f"{g.stage}.seeds", params),
                     load_section(EvalConfig, g.eval_key, params),
                     load_section(SceneLoadConfig, g.data_key, params, keys=EVAL_LOAD_KEYS))


def is_auto(node) -> bool:
    return isinstance(node, Mapping) and node.get("model") == AUTO


def candidate_field(params: Mapping, group: str, candidate: str) -> FieldConfig:
    """``capacity.<group>.candidates.<candidate>`` over the sized member ``capacity.<group>.member`` over its
    stage's defaults. A candidate changes sizes, not the kind of field."""
    g = TRAINING_GROUPS[group]
    member = section(params, f"capacity.{group}.member")
    member_key = g.member_key(member)
    key = f"capacity.{group}.candidates.{candidate}"
    base, over = section(params, member_key), section(params, key)
    over = {} if over is None else over
    if is_auto(base):
        raise ConfigError(f"capacity.{group}.member: {member!r} is `model: auto` itself; name a member with a "
                          f"field of its own")
    if not isinstance(over, Mapping):
        raise ConfigError(f"{key}: got {over!r}, expected a mapping of field knobs (depth, width, xyz_freqs, ...)")
    if "field" in over:
        raise ConfigError(f"{key}.field: a candidate sizes {member_key}'s field and cannot change its kind; "
                          f"remove it")
    layers = [section(params, k) for k in field_layers(group)]
    field = build(FieldConfig, {k: v for layer in (*layers, base, over) for k, v in layer.items()}, key, strict=True)
    check_field_family(field, g.family, key)
    return field


@dataclass(frozen=True)
class StabilityConfig:
    """``stability``: short runs of named training members with their learning rate (and its final value)
    multiplied, to find where a method diverges (non-finite loss), collapses (renders only the background; the
    threshold is the training's ``collapse_opacity``) or stalls."""
    steps: int = spec(300, lo=1, hi=1_000_000)
    seed: int = spec(0, lo=0)
    stall_db: float = spec(1.0, lo=0.0, hi=100.0)          # less than this above an empty field's PSNR: stalled
    # the held-out views scored at this width (0: the scene's): the outcome needs a PSNR and an opacity, not a
    # full-size image, and a probe's field is still dense, so its render costs every sample of every ray
    eval_resolution: int = spec(0, lo=0, hi=100_000)


@dataclass(frozen=True)
class CapacityConfig:
    """``capacity``: every candidate trains ``steps`` steps; the choice is the candidate with the fewest parameters
    whose test PSNR is within ``tolerance_db`` of the best."""
    steps: int = spec(300, lo=1, hi=1_000_000)
    seed: int = spec(0, lo=0)
    tolerance_db: float = spec(0.5, lo=0.0, hi=100.0)
    val_views: int = spec(0, lo=0, hi=100_000)            # validation views scored, spread over the split (0: all)



"""Every section of params.yaml checked at once, and how the sections fit together, before any stage runs.

Each stage also checks its own params before it reads any data; this check (stage ``check_params``, which every
stage depends on) adds what no single stage can see: a fine-tuning run or a weight map naming a model that is not
pretrained, fine-tuning seeds that were not pretrained, a delta map from a model without a deformation, a stability
probe of a member that does not exist. So a typo in the last section stops ``dvc repro`` before the first training.
"""
from __future__ import annotations

from typing import Mapping

from nerfpipe.config.finetune import (
    MASK_VARIANTS,
    DeltaMapConfig,
    EvalFinetuneConfig,
    FinetuneTrainConfig,
    MSEMapConfig,
    eval_steps,
    load_start_seeds,
    map_factor,
    sampler_knobs,
)
from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig, ImageDataConfig
from nerfpipe.config.nerf import (
    TRAINING_GROUPS,
    CapacityConfig,
    FieldConfig,
    StabilityConfig,
    candidate_field,
    group_eval,
    is_auto,
    member_run,
)
from nerfpipe.config.report import ReportConfig
from nerfpipe.config.scenes import DynamicSceneConfig, StaticSceneConfig
from nerfpipe.core.params import ConfigError, load_list, load_section, member_names, section
from nerfpipe.image.metrics import METRICS
from nerfpipe.nerf.fields import FIELDS
from nerfpipe.nerf.pixel_samplers import SAMPLERS

SECTIONS = ("data", "ablate2d", "nerf", "train_static", "eval_static", "pretrain", "eval_pretrain", "weightmaps", "finetune",
            "eval_finetune", "stability", "capacity", "report")


def _only(params: Mapping, key: str, allowed: tuple[str, ...]) -> None:
    """A section read key by key: no key beyond ``allowed`` (a misspelt knob would silently keep its default)."""
    node = section(params, key)
    if not isinstance(node, Mapping):
        raise ConfigError(f"{key}: got {node!r}, expected a mapping with keys {', '.join(allowed)}")
    extra = [k for k in node if k not in allowed]
    if extra:
        raise ConfigError(f"{key}.{extra[0]}: unknown key; allowed keys: {', '.join(allowed)}")


def _subset(names: tuple, allowed: tuple, key: str, what: str) -> None:
    for i, name in enumerate(names):
        if name not in allowed:
            raise ConfigError(f"{key}[{i}]: {name!r} is not {what}; defined: {', '.join(map(str, allowed))}")


def check_all(params: Mapping) -> list[str]:
    """Build every config of every stage strictly and check the references between sections; returns the
    sections checked. Raises the first ConfigError."""
    unknown = [k for k in params if k not in SECTIONS]
    if unknown:
        raise ConfigError(f"params.yaml: unknown section {unknown[0]!r}; allowed: {', '.join(SECTIONS)}")
    _only(params, "data", ("image", "image_size", "static", "dynamic"))
    _only(params, "ablate2d", ("seeds", "train", "configs"))
    _only(params, "nerf", ("train", "field"))
    _only(params, "train_static", ("seeds", "train", "defaults", "variants"))
    _only(params, "pretrain", ("seeds", "train", "defaults", "models"))
    _only(params, "weightmaps", ("mse", "delta"))
    _only(params, "finetune", ("seeds", "start_seeds", "eval_at", "train", *SAMPLERS))
    for sampler in SAMPLERS:
        _only(params, f"finetune.{sampler}", ("models", *sampler_knobs(sampler)))
    _only(params, "stability", ("steps", "seed", "stall_db", "eval_resolution", "lr_scales", "static", "dynamic"))
    load_section(ImageDataConfig, "data", params, keys=("image", "image_size"))
    load_section(StaticSceneConfig, "data.static", params)
    load_section(DynamicSceneConfig, "data.dynamic", params)

    load_list("ablate2d.seeds", params)
    load_section(Fit2DTrainConfig, "ablate2d.train", params)
    for name in member_names("ablate2d.configs", params):
        load_section(Fit2DModelConfig, f"ablate2d.configs.{name}", params)

    runs = {group: {n: member_run(params, group, n).field for n in member_names(f"{g.stage}.{g.members}", params)}
            for group, g in TRAINING_GROUPS.items()}             # each member's own keys first, then who names them
    _check_member_references(params)
    members = {}      # stage -> member -> its field (an auto member: the sized member's, the kind it will have)
    for group, g in TRAINING_GROUPS.items():
        group_eval(params, group)
        sized = _check_capacity_group(params, group, runs[group])
        members[g.stage] = {n: sized if f is None else f for n, f in runs[group].items()}

    load_list("pretrain.seeds", params)
    for kind, cls in (("mse", MSEMapConfig), ("delta", DeltaMapConfig)):
        cfg = load_section(cls, f"weightmaps.{kind}", params)      # the names it gives: _check_member_references
        if kind == "delta" and not FIELDS[members["pretrain"][cfg.model].field].deforms:
            raise ConfigError(f"weightmaps.delta.model: {cfg.model!r} is a "
                              f"{members['pretrain'][cfg.model].field!r} field without a deformation; name a "
                              f"model whose field deforms ({', '.join(k for k, f in FIELDS.items() if f.deforms)})")
        if kind == "delta":
            map_factor(cfg, section(params, "data.dynamic.resolution"))

    load_list("finetune.seeds", params)
    load_start_seeds(params)
    eval_steps(load_list("finetune.eval_at", params, float), section(params, "pretrain.train.steps"))
    load_section(FinetuneTrainConfig, "finetune.train", params)
    for sampler in SAMPLERS:
        load_list(f"finetune.{sampler}.models", params, str, allow_empty=True)
        load_section(SAMPLERS[sampler].knobs, f"finetune.{sampler}", params, keys=sampler_knobs(sampler))
    load_section(EvalFinetuneConfig, "eval_finetune", params)

    load_section(StabilityConfig, "stability", params, keys=("steps", "seed", "stall_db", "eval_resolution"))
    for i, scale in enumerate(load_list("stability.lr_scales", params, float)):
        if not scale > 0:
            raise ConfigError(f"stability.lr_scales[{i}]: got {scale!r}, allowed: > 0 (a multiple of the learning rate)")
    for group, g in TRAINING_GROUPS.items():
        probed = load_list(f"stability.{group}", params, str, allow_empty=True)
        for i, name in enumerate(probed):
            if is_auto(section(params, f"{g.stage}.{g.members}.{name}")):
                raise ConfigError(f"stability.{group}[{i}]: {name!r} is `model: auto`; a stability probe needs a "
                                  f"member with a field of its own")
    _only(params, "capacity", ("steps", "seed", "tolerance_db", "val_views", *TRAINING_GROUPS))
    load_section(CapacityConfig, "capacity", params, keys=("steps", "seed", "tolerance_db", "val_views"))
    load_section(ReportConfig, "report", params)
    _check_metric_sizes(params)
    return list(params)


# Which scene's frames each evaluation section scores.
EVALUATED_SCENES = (("eval_static", "data.static"), ("eval_pretrain", "data.dynamic"), ("eval_finetune", "data.dynamic"))


def _check_metric_sizes(params: Mapping) -> None:
    """Every perceptual metric an evaluation asks for fits the frames it scores and their moving crops (MS-SSIM
    needs 44 px), so a size edit fails here and not at the evaluation after training. (Each section checks its
    own crop; a crop is cut to the frame, so the frame bounds it too.)"""
    for eval_key, scene_key in EVALUATED_SCENES:
        resolution = section(params, f"{scene_key}.resolution")
        wanted = section(params, eval_key).get("perceptual", ())
        for name in wanted:
            need = METRICS[name].min_size
            if resolution < need:        # the section's own check covers its crop; a crop is cut to the frame
                raise ConfigError(f"{scene_key}.resolution: got {resolution}, but {eval_key}.perceptual has {name}, "
                                  f"which needs images of at least {need} px; allowed: >= {need}, or drop {name}")


def _raw(params: Mapping, key: str, default=None):
    try:
        return section(params, key)
    except ConfigError:
        return default


def _member_reference_edits(params: Mapping) -> list[tuple[str, str]]:
    """(problem, edit) for every key that names a training member, pretrained model or seed that is not defined:
    after a member set is narrowed, every such key at once, each with the value that makes it valid (a list keeps
    its defined names; a single name becomes the first defined one of the right kind)."""
    try:
        groups = {group: member_names(f"{g.stage}.{g.members}", params) for group, g in TRAINING_GROUPS.items()}
    except ConfigError:
        return []                            # the member sets themselves are wrong: the full check says how
    out = []

    def missing_one(key: str, allowed: tuple, what: str, index: bool = True, pick=None) -> None:
        value = _raw(params, key)
        if isinstance(value, str) and value not in allowed:
            choice = next((n for n in allowed if pick is None or pick(n)), None)
            out.append((f"{key}{'[0]' if index else ''}: {value!r} is not {what}; defined: {', '.join(allowed)}",
                        f"{key}: {choice}" if choice else f"{key}: (no defined one fits; define one)"))

    def missing_list(key: str, allowed: tuple, what: str) -> None:
        value = _raw(params, key)
        if isinstance(value, list):
            bad = [(i, v) for i, v in enumerate(value) if v not in allowed]
            if bad:
                i, v = bad[0]
                kept = [v for v in value if v in allowed]
                out.append((f"{key}[{i}]: {v!r} is not {what}; defined: {', '.join(map(str, allowed))}",
                            f"{key}: [{', '.join(map(str, kept))}]"))

    for group, g in TRAINING_GROUPS.items():
        own = lambda n, g=g: not is_auto(_raw(params, f"{g.stage}.{g.members}.{n}"))
        missing_one(f"capacity.{group}.member", groups[group], f"a member of {g.stage}.{g.members}", pick=own)
    pretrained = groups["dynamic"]
    what = "a pretrained model (pretrain.models)"
    deforms = lambda n: getattr(FIELDS.get((_raw(params, f"pretrain.models.{n}") or {}).get("field")), "deforms",
                                False)
    missing_one("weightmaps.mse.model", pretrained, what)
    missing_one("weightmaps.delta.model", pretrained, what, pick=deforms)
    variants = _raw(params, "weightmaps.delta.variants", [])
    if isinstance(variants, list) and any(MASK_VARIANTS[v].source.startswith("colour") for v in variants
                                          if v in MASK_VARIANTS):
        missing_one("weightmaps.delta.colour_model", pretrained, what, index=False)
    seeds, starts = _raw(params, "pretrain.seeds"), _raw(params, "finetune.start_seeds")
    if isinstance(seeds, list) and seeds and isinstance(starts, list):
        bad = [(i, v) for i, v in enumerate(starts) if isinstance(v, int) and v not in seeds]
        if bad:
            i, v = bad[0]
            kept = [v for v in starts if v in seeds] or seeds[:1]
            out.append((f"finetune.start_seeds[{i}]: {v!r} is not a pretrained seed (pretrain.seeds); defined: "
                        f"{', '.join(map(str, seeds))}", f"finetune.start_seeds: [{', '.join(map(str, kept))}]"))
    for sampler in SAMPLERS:
        missing_list(f"finetune.{sampler}.models", pretrained, what)
    for group, g in TRAINING_GROUPS.items():
        missing_list(f"stability.{group}", groups[group], f"a member of {g.stage}.{g.members}")
    return out


def _check_member_references(params: Mapping) -> None:
    """One error for every key a narrowed member set left dangling, with the edits that fix them all."""
    edits = _member_reference_edits(params)
    if edits:
        first, edit = edits[0]
        more = "".join(f"; {p} (edit: {e})" for p, e in edits[1:])
        raise ConfigError(f"{first} (edit: {edit}){more}" if not more else
                          f"{first} (edit: {edit}); and {len(edits) - 1} more{more}")


def _check_capacity_group(params: Mapping, group: str, fields: Mapping) -> FieldConfig:
    """``capacity.<group>``: the sized member exists and has a field of its own; every candidate builds. Returns
    the sized member's field (what an auto member of the group will be, up to sizes)."""
    key = f"capacity.{group}"
    g = TRAINING_GROUPS[group]
    _only(params, key, ("member", "candidates"))
    member = section(params, f"{key}.member")
    _subset((member,), tuple(fields), f"{key}.member", f"a member of {g.stage}.{g.members}")
    for name in member_names(f"{key}.candidates", params):
        candidate_field(params, group, name)
    return fields[member]

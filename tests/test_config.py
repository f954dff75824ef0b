import math

import pytest
import yaml

from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig
from nerfpipe.config.nerf import FieldConfig
from nerfpipe.core.params import ConfigError, build, load_list, load_section, member_names
from tests.conftest import REPO


def _model(**kw):
    return build(Fit2DModelConfig, {"layers": 5, "width": 1024, "freqs": 10, "pe": True, **kw}, "ablate2d.configs.l5")


def test_unknown_key_names_path():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.widht: unknown key; allowed keys: layers, width"):
        _model(widht=3)


def test_wrong_type_names_path_value_and_expectation():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.width: got 'wide' \(str\), expected an integer"):
        _model(width="wide")
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.pe: got 1 \(int\), expected true/false"):
        _model(pe=1)


def test_out_of_range_and_non_finite_name_what_is_allowed():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.width: got 0, allowed: >= 1 and <= 8192"):
        _model(width=0)
    with pytest.raises(ConfigError, match=r"ablate2d\.train\.lr: got -0\.1, allowed: > 0\.0"):
        build(Fit2DTrainConfig, {"lr": -0.1}, "ablate2d.train")
    with pytest.raises(ConfigError, match=r"ablate2d\.train\.precision: got 'fp16', allowed: 'auto', 'fp32', 'bf16'"):
        build(Fit2DTrainConfig, {"precision": "fp16"}, "ablate2d.train")
    for bad in (math.nan, math.inf, "nan", yaml.safe_load("x: .inf")["x"]):
        with pytest.raises(ConfigError, match=r"ablate2d\.train\.lr: got .*, expected a finite number"):
            build(Fit2DTrainConfig, {"lr": bad}, "ablate2d.train")


def test_yaml_exponent_without_dot_is_a_number():
    # YAML 1.1 reads 1e-3 as a string; the config accepts it as the number it means
    raw = yaml.safe_load("lr: 1e-3")
    assert build(Fit2DTrainConfig, raw, "ablate2d.train").lr == pytest.approx(1e-3)


def test_strict_loading_refuses_a_code_default():
    params = {"ablate2d": {"train": {"epochs": 3, "batch_size": 8, "lr": 1e-3, "lr_final": 1e-4, "precision": "fp32"}}}
    with pytest.raises(ConfigError, match=r"ablate2d\.train\.log_every: missing; every knob that shapes a result is "
                                          r"a param"):
        load_section(Fit2DTrainConfig, "ablate2d.train", params)
    # library callers may lean on defaults
    assert load_section(Fit2DTrainConfig, "ablate2d.train", params, strict=False).log_every == 10


def test_member_defaults_are_merged_and_keys_restricted():
    params = {"s": {"defaults": {"field": "nerf5d", "depth": 4, "width": 64, "skips": []},
                    "variants": {"a": {"width": 32}}}}
    cfg = load_section(FieldConfig, "s.variants.a", params, defaults="s.defaults", strict=False)
    assert (cfg.depth, cfg.width, cfg.field) == (4, 32, "nerf5d")
    only = load_section(Fit2DModelConfig, "m", {"m": {"layers": 2, "width": 3, "freqs": 1, "pe": True}},
                        keys=("layers", "width"), strict=False)
    assert (only.layers, only.width, only.freqs) == (2, 3, Fit2DModelConfig().freqs)


def test_field_config_kind_checks():
    base = {"field": "nerf5d", "depth": 4, "skips": [], "point_sampler": "occupancy", "n_fine": 0}
    with pytest.raises(ConfigError, match=r"v\.time_freqs: only tnerf and dnerf use it; remove it for field 'nerf5d'"):
        build(FieldConfig, {**base, "time_freqs": 4}, "v")
    with pytest.raises(ConfigError, match=r"v\.deform_depth: missing; field 'dnerf' needs it"):
        build(FieldConfig, {**base, "field": "dnerf", "time_freqs": 4}, "v")
    with pytest.raises(ConfigError, match=r"v\.skips: \[4\] out of range.*allowed: 0 \.\. 2 for depth 4"):
        build(FieldConfig, {**base, "skips": [4]}, "v")


def test_lists_and_member_names():
    assert load_list("p.seeds", {"p": {"seeds": [0, 3]}}) == (0, 3)
    with pytest.raises(ConfigError, match=r"p\.seeds: \[1, 1\] has repeated entries"):
        load_list("p.seeds", {"p": {"seeds": [1, 1]}})
    with pytest.raises(ConfigError, match=r"p\.seeds: empty"):
        load_list("p.seeds", {"p": {"seeds": []}})
    with pytest.raises(ConfigError, match=r"p\.v: key 'a-b' must be a name of letters, digits or '_'"):
        member_names("p.v", {"p": {"v": {"a-b": {}}}})


def test_missing_section_and_file(tmp_path):
    (tmp_path / "params.yaml").write_text("data: {}\n")
    with pytest.raises(ConfigError, match="ablate2d: missing section"):
        load_section(Fit2DTrainConfig, "ablate2d.train", params_file=tmp_path / "params.yaml")
    with pytest.raises(ConfigError, match="params file not found"):
        load_section(Fit2DTrainConfig, "ablate2d.train", params_file=tmp_path / "nope.yaml")


def test_configs_are_frozen():
    import dataclasses
    cfg = _model()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.width = 3


def test_every_stage_of_the_repo_builds_its_config_strictly():
    # configure() of every stage on the committed params.yaml: the full check of every knob, no data read
    from tests.dvc_checks import params_problems
    assert params_problems(REPO) == []


def _report_scale_overrides() -> list[tuple[str, object]]:
    """The `-S key=value` pairs of the Makefile's REPORT_SCALE, values parsed as DVC does (YAML)."""
    import re
    block = re.search(r"^REPORT_SCALE := (.*?)\n\n", (REPO / "Makefile").read_text(), re.S | re.M).group(1)
    pairs = re.findall(r"-S '([^=':]+):([^=']+)=([^']*)'", block)
    assert len(pairs) == block.count("-S "), "every -S names its params file (DVC reads a bare key from the root's)"
    assert {f for f, _, _ in pairs} == {"profiles/lego/params.yaml"}
    return [(k, yaml.safe_load(v)) for _, k, v in pairs]


def test_make_report_scale_sets_the_reports_network_and_schedule_on_the_lego_profile(monkeypatch):
    if not (REPO.parent / "shared" / "datasets" / "dnerf" / "lego").is_dir():
        pytest.skip("../shared/datasets (the real lego scenes the profile reads) is absent")
    monkeypatch.chdir(REPO / "profiles" / "lego")            # its data paths are relative to its folder
    from nerfpipe.config.finetune import eval_steps
    from nerfpipe.config.nerf import member_run
    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    params = load_params(REPO / "profiles" / "lego" / "params.yaml")       # the target runs in that folder
    assert "nerf_synthetic/lego" in params["data"]["static"]["source"] and params["data"]["static"]["resolution"] == 400
    assert "dnerf/lego" in params["data"]["dynamic"]["source"]
    overrides = _report_scale_overrides()
    assert len(overrides) >= 20
    for key, value in overrides:
        *parents, leaf = key.split(".")
        node = params
        for part in parents:
            node = node[part]                       # a typo in the Makefile is a KeyError here
        node[leaf] = value
    check_all(params)
    static = member_run(params, "static", "nerf5d")
    tnerf = member_run(params, "dynamic", "tnerf")
    dnerf = member_run(params, "dynamic", "dnerf")
    for field in (static.field, tnerf.field, dnerf.field):
        assert (field.depth, field.width, tuple(field.skips), field.sigma_activation) == (8, 256, (4,), "relu")
        assert (field.point_sampler, field.n_coarse, field.n_fine, field.fine_network) == ("hierarchical", 64, 128,
                                                                                           True)
    assert (dnerf.field.deform_depth, dnerf.field.deform_width, tuple(dnerf.field.deform_skips)) == (8, 256, (4,))
    assert (dnerf.field.time_freqs, dnerf.field.deform_head_init, dnerf.field.lr_scale) == (10, "uniform", 1.0)
    assert dnerf.train.steps == 50_000 and static.train.steps == 140_000
    steps = eval_steps(tuple(params["finetune"]["eval_at"]), dnerf.train.steps)
    assert steps == (100_000, 140_000, 190_000, 200_000)
    assert steps[-1] - dnerf.train.steps == 150_000          # the delta run's guided steps (Sec. 6)


def test_the_colour_masks_model_must_be_pretrained_where_a_colour_mask_is_scored():
    import copy

    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    params = load_params(REPO / "params.yaml")
    bad = copy.deepcopy(params)
    bad["weightmaps"]["delta"]["colour_model"] = "t9"
    with pytest.raises(ConfigError, match=r"weightmaps\.delta\.colour_model: 't9' is not a pretrained model"):
        check_all(bad)
    # without a colour variant the key names nothing that runs
    bad["weightmaps"]["delta"].update(variants=["report", "render"], mask="render")
    check_all(bad)


def test_check_params_refuses_a_delta_map_width_that_does_not_tile_the_frames():
    import copy

    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    params = load_params(REPO / "params.yaml")
    width = params["data"]["dynamic"]["resolution"]
    bad = copy.deepcopy(params)
    bad["weightmaps"]["delta"]["resolution"] = width - 1
    with pytest.raises(ConfigError, match=rf"weightmaps\.delta\.resolution: {width - 1} does not divide "
                                          rf"data\.dynamic\.resolution {width}"):
        check_all(bad)
    bad["weightmaps"]["delta"]["resolution"] = width // 2
    check_all(bad)


@pytest.mark.parametrize("edit, message", [
    (lambda p: p["eval_pretrain"].update(crop=40),
     r"eval_pretrain\.crop: got 40, but msssim needs images of at least 44 px"),
    (lambda p: p["eval_finetune"].update(crop=32),
     r"eval_finetune\.crop: got 32, but msssim needs images of at least 44 px"),
    (lambda p: p["data"]["dynamic"].update(resolution=40),     # crop 48 is cut to the 40 px frame
     r"data\.dynamic\.resolution: got 40, but eval_pretrain\.perceptual has msssim, which needs images of at least 44"),
    (lambda p: p["data"]["static"].update(resolution=36),
     r"data\.static\.resolution: got 36, but eval_static\.perceptual has msssim"),
])
def test_check_params_refuses_sizes_a_metric_cannot_score(edit, message):
    """MS-SSIM's three scales need 44 px: a crop or a frame below that fails the check, not the evaluation."""
    import copy

    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    params = load_params(REPO / "params.yaml")
    check_all(params)
    bad = copy.deepcopy(params)
    edit(bad)
    with pytest.raises(ConfigError, match=message):
        check_all(bad)
    for key in ("eval_static", "eval_pretrain", "eval_finetune"):      # without MS-SSIM the same sizes are fine
        bad[key]["perceptual"] = [m for m in bad[key]["perceptual"] if m not in ("msssim", "vif")]
    check_all(bad)


def test_a_narrowed_member_set_gets_every_dangling_key_and_edits_that_make_it_pass():
    """Keeping one static variant, one dynamic model and one pretrained seed leaves keys in capacity, stability,
    weightmaps and finetune naming removed members or seeds: one error lists them all, each with an edit, and the edits together pass the check."""
    import copy
    import re

    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    params = load_params(REPO / "params.yaml")
    narrow = copy.deepcopy(params)
    narrow["train_static"]["variants"] = {"nerf3d": narrow["train_static"]["variants"]["nerf3d"]}
    narrow["pretrain"]["models"] = {"dnerf": narrow["pretrain"]["models"]["dnerf"]}
    narrow["pretrain"]["seeds"] = [0]                       # and one pretrained seed: one fine-tuning start
    with pytest.raises(ConfigError) as err:
        check_all(narrow)
    message = str(err.value)
    edits = dict(e.split(": ", 1) for e in re.findall(r"\(edit: ([^)]*)\)", message))
    assert message.startswith("capacity.static.member[0]: 'nerf5d' is not a member of train_static.variants")
    assert edits == {"capacity.static.member": "nerf3d", "capacity.dynamic.member": "dnerf",
                     "weightmaps.delta.colour_model": "dnerf", "finetune.start_seeds": "[0]",
                     "finetune.uniform.models": "[dnerf]", "finetune.delta.models": "[]", "stability.static": "[]"}
    for key, value in edits.items():
        *parents, last = key.split(".")
        node = narrow
        for part in parents:
            node = node[part]
        node[last] = yaml.safe_load(value)
    check_all(narrow)

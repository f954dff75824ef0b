"""Right-sizing: the choice rule, candidates built over the sized member, and the member files that let a new
choice retrain only the `model: auto` members."""
import copy

import pandas as pd
import pytest
import yaml

from nerfpipe.config.nerf import candidate_field
from nerfpipe.config.pipeline import check_all
from nerfpipe.core.params import ConfigError
from nerfpipe.evaluation.capacity import choose
from nerfpipe.pipeline.members import auto_flags, chosen_field, member_file, write_member_files
from tests.conftest import REPO

PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


def _table():
    return pd.DataFrame([
        {"candidate": "big", "psnr": 22.0, "params": 400_000, "train_seconds": 30.0},
        {"candidate": "mid", "psnr": 21.7, "params": 100_000, "train_seconds": 20.0},
        {"candidate": "mid_fast", "psnr": 21.6, "params": 100_000, "train_seconds": 12.0},
        {"candidate": "tiny", "psnr": 20.0, "params": 10_000, "train_seconds": 10.0}])


def test_choice_is_the_smallest_within_tolerance_ties_broken_by_speed():
    assert choose(_table(), 0.5)["candidate"] == "mid_fast"     # tiny is 2 dB off; two mids tie on size
    assert choose(_table(), 0.0)["candidate"] == "big"
    assert choose(_table(), 5.0)["candidate"] == "tiny"


def test_a_candidate_overrides_the_sized_member_over_the_stage_defaults():
    params = copy.deepcopy(PARAMS)
    params["capacity"]["static"]["candidates"]["wide"] = {"width": 200}
    field = candidate_field(params, "static", "wide")
    assert field.width == 200 and field.depth == params["nerf"]["field"]["depth"] and field.field == "nerf5d"
    dynamic = candidate_field(params, "dynamic", "default")
    assert dynamic.field == "tnerf" and dynamic.time_freqs == params["pretrain"]["models"]["tnerf"]["time_freqs"]


def _choices():
    field = {**PARAMS["nerf"]["field"], **PARAMS["train_static"]["defaults"], "width": 64, "skips": []}
    return {"static": {"candidate": "small", "psnr": 20.0, "params": 1234, "field_config": field},
            "dynamic": {"candidate": "default", "psnr": 19.0, "params": 5678,
                        "field_config": {**PARAMS["pretrain"]["defaults"], "field": "tnerf", "time_freqs": 6}}}


def test_member_files_change_only_for_auto_members(tmp_path):
    params = copy.deepcopy(PARAMS)
    params["train_static"]["variants"]["auto"] = {"model": "auto"}
    flags = auto_flags(params)
    assert flags["train_static"]["auto"] and not flags["train_static"]["nerf5d"]
    assert write_member_files(flags, _choices(), tmp_path) == ["train_static.variants.auto"]
    before = {p.name: p.read_bytes() for p in member_file("train_static", "x", tmp_path).parent.glob("*.json")}
    field, name = chosen_field("train_static", "auto", tmp_path)
    assert name == "small" and field.width == 64 and field.field == "nerf5d"

    other = _choices()
    other["static"].update(candidate="wide", field_config={**other["static"]["field_config"], "width": 256})
    write_member_files(flags, other, tmp_path)
    after = {p.name: p.read_bytes() for p in member_file("train_static", "x", tmp_path).parent.glob("*.json")}
    assert set(after) == set(before) == {f"{n}.json" for n in params["train_static"]["variants"]}
    assert [n for n in after if after[n] != before[n]] == ["auto.json"]
    assert chosen_field("train_static", "auto", tmp_path)[0].width == 256


def test_chosen_field_errors_name_the_file_and_the_fix(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"members/pretrain/tnerf\.json: missing; .*dvc repro capacity_choice"):
        chosen_field("pretrain", "tnerf", tmp_path)
    write_member_files(auto_flags(PARAMS), _choices(), tmp_path)
    with pytest.raises(ConfigError, match=r"tnerf\.json: pretrain member 'tnerf' is not `model: auto`"):
        chosen_field("pretrain", "tnerf", tmp_path)


def test_auto_members_pass_the_whole_check_with_the_sized_members_kind():
    params = copy.deepcopy(PARAMS)
    params["train_static"]["variants"]["auto"] = {"model": "auto"}
    params["pretrain"]["models"]["auto"] = {"model": "auto"}
    check_all(params)
    params["stability"]["static"] = ["auto"]
    with pytest.raises(ConfigError, match=r"stability\.static\[0\]: 'auto' is `model: auto`"):
        check_all(params)
    params["stability"]["static"] = []
    params["weightmaps"]["delta"]["model"] = "auto"          # sized on tnerf: no deformation
    with pytest.raises(ConfigError, match=r"weightmaps\.delta\.model: 'auto' is a 'tnerf' field"):
        check_all(params)


def test_a_candidate_is_scored_on_capacity_val_views_spread_over_the_split(monkeypatch):
    from nerfpipe.config.nerf import CapacityConfig, FieldConfig, NeRFTrainConfig
    from nerfpipe.config.scenes import SceneLoadConfig
    from nerfpipe.pipeline import capacity as capacity_module
    loads = []

    def fake_load(cfg, scene, split, *, dynamic, max_frames=None, spread_frames=None):
        loads.append((split, max_frames, spread_frames))
    monkeypatch.setattr(capacity_module, "load_split", fake_load)
    monkeypatch.setattr(capacity_module, "train_nerf", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("train")))
    for views, spread in ((10, 10), (0, None)):
        loads.clear()
        run = capacity_module.CapacityRun(FieldConfig(), NeRFTrainConfig(eval_views=2), SceneLoadConfig(),
                                          CapacityConfig(steps=5, val_views=views))
        with pytest.raises(RuntimeError, match="train"):
            capacity_module.capacity_candidate("static", "tiny", run)
        # the training monitor is the first eval_views views; the score is on val_views spread (None: all)
        assert loads == [("train", None, None), ("val", 2, None), ("val", None, spread)]

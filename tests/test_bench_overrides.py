"""The time-to-PSNR benchmark's ``--set KEY=VALUE``: edits only keys params.yaml has, reads YAML values (1e-3 as
a number) and names the missing key and what its section holds; its probe views spread over a split."""
import pytest

from bench.time_to_psnr import apply_overrides, merge_result, spread


def test_set_edits_nested_keys_with_yaml_values():
    params = {"pretrain": {"train": {"lr": 4e-3, "steps": 800}, "models": {"dnerf": {"time_freqs": 10}}}}
    edits = apply_overrides(params, ["pretrain.train.lr=1e-3", "pretrain.models.dnerf.time_freqs=4",
                                     "pretrain.train.steps=1200"])
    assert params["pretrain"]["train"] == {"lr": 1e-3, "steps": 1200}
    assert params["pretrain"]["models"]["dnerf"]["time_freqs"] == 4
    assert edits == {"pretrain.train.lr": 1e-3, "pretrain.models.dnerf.time_freqs": 4, "pretrain.train.steps": 1200}
    assert isinstance(edits["pretrain.models.dnerf.time_freqs"], int)


def test_set_adds_to_a_group_overlay_only_keys_of_the_section_it_overlays():
    params = {"nerf": {"train": {"lr": 4e-3, "one_time_per_batch": False}, "field": {"width": 96}},
              "pretrain": {"train": {"steps": 800}, "defaults": {}}}
    apply_overrides(params, ["pretrain.train.lr=1e-3", "pretrain.defaults.width=128"])
    assert params["pretrain"] == {"train": {"steps": 800, "lr": 1e-3}, "defaults": {"width": 128}}
    assert params["nerf"]["train"]["lr"] == 4e-3                     # the shared section is left as it was
    with pytest.raises(SystemExit, match="pretrain.train has no key 'lrr'; it has lr, one_time_per_batch, steps"):
        apply_overrides(params, ["pretrain.train.lrr=1"])
    with pytest.raises(SystemExit, match="pretrain.defaults has no key 'lr'; it has width"):
        apply_overrides(params, ["pretrain.defaults.lr=1"])    # a train key is not a field key


@pytest.mark.parametrize("assignment, message", [
    ("pretrain.train.lrr=1e-3", "pretrain.train has no key 'lrr'; it has lr, steps"),
    ("pretrain.trian.lr=1e-3", "pretrain has no key 'trian'; it has train"),
    ("pretrain.train.lr.x=1", "pretrain.train.lr has no key 'x'; it has no keys (not a mapping)"),
    ("pretrain.train.lr", "expected KEY=VALUE"),
])
def test_set_refuses_keys_params_do_not_have(assignment, message):
    params = {"pretrain": {"train": {"lr": 4e-3, "steps": 800}}}
    with pytest.raises(SystemExit, match=message.replace(".", r"\.").replace("(", r"\(").replace(")", r"\)")):
        apply_overrides(params, [assignment])
    assert params == {"pretrain": {"train": {"lr": 4e-3, "steps": 800}}}


def _row(seed, psnr, **overrides):
    return {"scene": "dnerf_lego", "model": "dnerf", "overrides": overrides, "seed": seed, "psnr": psnr}


def test_a_rerun_replaces_its_row_and_another_seed_is_kept_beside_it():
    rows = [{"scene": "dnerf_lego", "model": "dnerf", "overrides": {}, "psnr": 20.0},  # written before seeds were
            _row(0, 21.0, **{"pretrain.train.lr": 1e-3})]
    rows = merge_result(rows, _row(1, 22.0))
    assert [(r.get("seed", 0), r["psnr"]) for r in rows] == [(0, 20.0), (0, 21.0), (1, 22.0)]
    rows = merge_result(rows, _row(0, 23.0))  # same scene, model, edits and seed as the first row
    assert [(r.get("seed", 0), r["psnr"]) for r in rows] == [(0, 21.0), (1, 22.0), (0, 23.0)]


def test_probe_views_are_spread_over_the_split_and_never_repeat():
    assert spread(200, 8) == [0, 25, 50, 75, 100, 125, 150, 175]
    assert spread(11, 8) == list(range(8))          # the D-NeRF lego's 11 val frames: the first 8, not 0, 1, ... twice
    assert spread(5, 8) == [0, 1, 2, 3, 4]           # fewer frames than asked: each once

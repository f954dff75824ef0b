"""Named sweeps: parsing sweeps.yaml, every combination checked before anything is queued, and the table read
back from `dvc exp show --json` (its 3.x layout)."""
import pytest
import yaml

from nerfpipe.core.errors import UserError
from nerfpipe.core.params import ConfigError
from nerfpipe.pipeline.sweeps import Sweep, check_sweep, experiment_rows, load_sweep
from tests.conftest import REPO

PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


def test_every_committed_sweep_parses_and_passes_the_params_check():
    names = yaml.safe_load((REPO / "sweeps.yaml").read_text())
    assert names
    for name in names:
        sweep = load_sweep(name, REPO / "sweeps.yaml")
        assert len(sweep.combinations()) >= 2
        check_sweep(sweep, PARAMS)


def test_combinations_are_the_product_of_the_overrides(tmp_path):
    path = tmp_path / "sweeps.yaml"
    path.write_text("grid:\n  target: eval_finetune\n  set: ['finetune.delta.mix=0.2,0.8', 'finetune.seeds=[0],[1]']\n")
    sweep = load_sweep("grid", path)
    assert sweep.combinations() == [{"finetune.delta.mix": "0.2", "finetune.seeds": "[0]"},
                                    {"finetune.delta.mix": "0.2", "finetune.seeds": "[1]"},
                                    {"finetune.delta.mix": "0.8", "finetune.seeds": "[0]"},
                                    {"finetune.delta.mix": "0.8", "finetune.seeds": "[1]"}]
    with pytest.raises(UserError, match=r"no sweep named 'nope'; defined: grid"):
        load_sweep("nope", path)
    path.write_text("bad:\n  set: ['finetune.delta.mix']\n")
    with pytest.raises(UserError, match=r"bad\.set: 'finetune\.delta\.mix' is not 'key=value1,value2,\.\.\.'"):
        load_sweep("bad", path)


def test_a_bad_value_stops_the_sweep_before_queueing():
    sweep = Sweep("mix", "eval_finetune", (("finetune.delta.mix", ("0.5", "1.5")),))
    with pytest.raises(ConfigError, match=r"sweep mix \(finetune\.delta\.mix=1\.5\): finetune\.delta\.mix: got 1\.5"):
        check_sweep(sweep, PARAMS)
    with pytest.raises(ConfigError, match=r"finetune\.delta\.mixx: no such key"):
        check_sweep(Sweep("typo", "", (("finetune.delta.mixx", ("0.5",)),)), PARAMS)


def _rev(name, mix, psnrs):
    metrics = {f"metrics/finetune/tnerf-delta-{s}.json": {"data": {"model": "tnerf", "sampler": "delta", "psnr": p,
                                                                    "ssim": 0.5}} for s, p in enumerate(psnrs)}
    metrics["metrics/static/nerf5d-0.json"] = {"data": {"psnr": 99.0}}
    return {"rev": "abc", "name": name, "data": {"params": {"params.yaml": {"data": {"finetune": {"delta": {"mix": mix}}}}},
                                                 "metrics": metrics}}


def test_rows_from_exp_show_average_the_seeds_of_each_run():
    shown = [{"rev": "workspace", "data": {}},
             {"rev": "base", "experiments": [{"revs": [_rev("mix-0-x", 0.2, [20.0, 22.0])]},
                                             {"revs": [_rev("mix-1-x", 0.8, [23.0, 23.0])]},
                                             {"revs": [_rev("other-0-x", 0.5, [1.0])]}]}]
    rows = experiment_rows(shown, Sweep("mix", "", (("finetune.delta.mix", ("0.2", "0.8")),)))
    assert rows["experiment"].tolist() == ["mix-0-x", "mix-1-x"]
    assert rows["finetune.delta.mix"].tolist() == [0.2, 0.8]
    assert rows["tnerf-delta.psnr"].tolist() == [21.0, 23.0]
    assert "nerf5d" not in " ".join(rows.columns)

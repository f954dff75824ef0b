import pytest
import yaml

from nerfpipe.config import Ablate2DConfig, ConfigError, Fit2DTrainConfig, build, load_section
from tests.conftest import REPO


def _ablate(**overrides):
    raw = {"train": {}, "configs": {"l5": {"layers": 5, "width": 1024, "freqs": 10, "pe": True}}}
    for key, value in overrides.items():
        node = raw
        *parents, leaf = key.split(".")
        for p in parents:
            node = node[p]
        node[leaf] = value
    return build(Ablate2DConfig, raw, "ablate2d")


def test_repo_params_are_valid():
    cfg = load_section(Ablate2DConfig, "ablate2d", params_file=REPO / "params.yaml")
    assert set(cfg.configs) == {"l3", "l4", "l5", "w64", "w256", "f2", "f5", "nope"}
    assert cfg.configs["nope"].pe is False and cfg.train.epochs == 40


def test_unknown_key_names_path():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.widht: unknown key; allowed keys: layers, width"):
        _ablate(**{"configs.l5.widht": 3})


def test_wrong_type_names_path_value_and_expectation():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.width: got 'wide' \(str\), expected an integer"):
        _ablate(**{"configs.l5.width": "wide"})
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.pe: got 1 \(int\), expected true/false"):
        _ablate(**{"configs.l5.pe": 1})


def test_out_of_range_names_allowed_range():
    with pytest.raises(ConfigError, match=r"ablate2d\.configs\.l5\.width: got 0, allowed: >= 1 and <= 8192"):
        _ablate(**{"configs.l5.width": 0})
    with pytest.raises(ConfigError, match=r"ablate2d\.train\.lr: got -0\.1, allowed: > 0\.0"):
        _ablate(**{"train.lr": -0.1})
    with pytest.raises(ConfigError, match=r"ablate2d\.train\.precision: got 'fp16', allowed: 'fp32', 'bf16'"):
        _ablate(**{"train.precision": "fp16"})


def test_yaml_exponent_without_dot_is_a_number():
    # YAML 1.1 reads 1e-3 as a string; the config accepts it as the number it means
    raw = yaml.safe_load("lr: 1e-3")
    assert build(Fit2DTrainConfig, raw, "ablate2d.train").lr == pytest.approx(1e-3)


def test_missing_section_and_file(tmp_path):
    (tmp_path / "params.yaml").write_text("data: {}\n")
    with pytest.raises(ConfigError, match="ablate2d: missing section"):
        load_section(Ablate2DConfig, "ablate2d", params_file=tmp_path / "params.yaml")
    with pytest.raises(ConfigError, match="params file not found"):
        load_section(Ablate2DConfig, "ablate2d", params_file=tmp_path / "nope.yaml")


def test_configs_are_frozen():
    cfg = _ablate()
    with pytest.raises(Exception):
        cfg.train.epochs = 3

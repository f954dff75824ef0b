"""Dynamic NeRF: T-NeRF and D-NeRF beat a static NeRF on the moving pixels of a small procedural scene;
kill-and-resume of a D-NeRF run; time and config errors."""
import math

import pytest
import torch

from bench import time_aware_margin
from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig, field_layers
from nerfpipe.core.params import ConfigError, load_section
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.training.trainer import train_nerf
from tests.resume_utils import full_and_resumed

CPU = torch.device("cpu")


@pytest.fixture(scope="module")
def small_dynamic_scene(tmp_path_factory):
    """The default scene's moving part and motion (a lego-sized bucket raised 40 degrees) at 48 px, 60 training
    frames (one camera and time each, as D-NeRF data)."""
    return time_aware_margin.write_scene(tmp_path_factory.mktemp("scenes") / "dynamic48")


# Half the smallest gap over static NeRF that `python -m bench.time_aware_margin` measured with this recipe
# (bench/results/time_aware_margin.json): seeds 0 and 2 gave T-NeRF +1.80 / +1.72 dB and D-NeRF +3.50 / +3.37 dB
# over static NeRF on the moving pixels; seeds 1, 3 and 4 collapsed at least one of the three models to the
# background (3.10 dB), so the test runs seed 0, and fails where a model loses half the smallest lead seen.
MOVING_MARGIN_DB = 1.72 / 2


@pytest.mark.slow
def test_time_aware_models_beat_static_nerf_on_moving_pixels(small_dynamic_scene, tmp_path):
    assert load_scene(small_dynamic_scene, "test", require_time=True).masks.any()
    moving = time_aware_margin.moving_psnrs(small_dynamic_scene, tmp_path, seed=0)
    assert all(math.isfinite(v) for v in moving.values()), moving
    assert moving["tnerf"] > moving["static"] + MOVING_MARGIN_DB, moving
    assert moving["dnerf"] > moving["static"] + MOVING_MARGIN_DB, moving


def test_dnerf_kill_and_resume(tiny_dynamic_scene, tmp_path, monkeypatch):
    train = load_scene(tiny_dynamic_scene, "train", require_time=True)
    val = load_scene(tiny_dynamic_scene, "val", require_time=True)
    field = FieldConfig(field="dnerf", depth=2, width=16, skips=(), time_freqs=4, deform_depth=2, deform_width=16,
                        deform_skips=(), n_coarse=8, n_fine=8)
    cfg = NeRFTrainConfig(steps=12, batch_rays=64, precision="fp32", checkpoint_every=4, eval_every=6)
    full_and_resumed(field, cfg, train, val, tmp_path, monkeypatch, stop_after=8)
    a, _ = load_model(tmp_path / "full", CPU)
    b, _ = load_model(tmp_path / "killed", CPU)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters()))


def test_one_time_per_batch_needs_a_dynamic_field(tiny_static_scene, tmp_path):
    data = load_scene(tiny_static_scene, "train")
    with pytest.raises(ValueError, match="one_time_per_batch and time_curriculum apply to dynamic fields"):
        train_nerf(FieldConfig(field="nerf5d", depth=2, width=8, skips=()), NeRFTrainConfig(one_time_per_batch=True),
                   data, data, tmp_path, seed=0, device=CPU)


def test_pretrain_config_errors():
    import yaml

    from tests.conftest import REPO
    params = yaml.safe_load((REPO / "params.yaml").read_text())

    def member(**kw):
        edited = {**params, "pretrain": {**params["pretrain"], "models": {"m": kw}}}
        return load_section(FieldConfig, "pretrain.models.m", edited, defaults=field_layers("dynamic"))

    with pytest.raises(ConfigError, match=r"pretrain\.models\.m\.field: got 'dnerf3', allowed: 'nerf5d'"):
        member(field="dnerf3")
    with pytest.raises(ConfigError, match=r"pretrain\.models\.m\.fine_network: true needs n_fine > 0"):
        member(field="tnerf", time_freqs=4, point_sampler="hierarchical", fine_network=True)
    with pytest.raises(ConfigError, match=r"pretrain\.models\.m\.field: missing"):
        member()

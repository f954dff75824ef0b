"""Dynamic NeRF: T-NeRF and D-NeRF beat a static NeRF on the moving pixels of a small procedural scene;
kill-and-resume of a D-NeRF run; time and config errors."""
import math

import pytest
import torch

from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig, field_layers
from nerfpipe.core.params import ConfigError, load_section
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.evaluation.scoring import evaluate_run
from nerfpipe.training.trainer import train_nerf
from tests.resume_utils import full_and_resumed

CPU = torch.device("cpu")


@pytest.fixture(scope="module")
def small_dynamic_scene(tmp_path_factory):
    """48 px, 60 training frames (one camera and time each, as D-NeRF data): the swinging arm is 2-4 px wide, which
    the 24 px fixture cannot resolve (there every model stays near 6 dB on the moving pixels)."""
    from nerfpipe.scenes.writer import write_procedural_scene
    out = tmp_path_factory.mktemp("scenes") / "dynamic48"
    write_procedural_scene(out, dynamic=True, resolution=48, n_train=60, n_val=2, n_test=3, seed=1, supersample=1,
                           progress=False)
    return out


@pytest.mark.slow
def test_time_aware_models_beat_static_nerf_on_moving_pixels(small_dynamic_scene, tmp_path):
    train = load_scene(small_dynamic_scene, "train", require_time=True)
    val = load_scene(small_dynamic_scene, "val", require_time=True)
    test = load_scene(small_dynamic_scene, "test", require_time=True)
    assert test.masks is not None and test.masks.any()
    cfg = NeRFTrainConfig(steps=1500, batch_rays=512, lr=4e-3, lr_final=4e-4, precision="fp32", eval_every=10_000,
                          grid_update_every=8)
    common = dict(depth=3, width=64, skips=(), xyz_freqs=6, dir_freqs=2, n_coarse=64, n_fine=0,
                  point_sampler="occupancy", grid_resolution=48)
    fields = {"static": FieldConfig(field="nerf5d", **common),
              "tnerf": FieldConfig(field="tnerf", time_freqs=4, **common),
              "dnerf": FieldConfig(field="dnerf", time_freqs=4, deform_depth=3, deform_width=64, deform_skips=(),
                                   **common)}
    moving = {}
    for name, field in fields.items():
        train_nerf(field, cfg, train, val, tmp_path / name, seed=0, device=CPU, progress=False)
        moving[name] = evaluate_run(tmp_path / name, test, CPU, precision="fp32", chunk=4096)[0]["psnr_moving"]
    assert all(math.isfinite(v) for v in moving.values()), moving
    assert moving["tnerf"] > moving["static"] + 0.3, moving
    assert moving["dnerf"] > moving["static"] + 0.3, moving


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
    with pytest.raises(ValueError, match="one_time_per_batch applies to dynamic fields"):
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

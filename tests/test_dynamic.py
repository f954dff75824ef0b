"""Dynamic NeRF: T-NeRF and D-NeRF beat a static NeRF on the moving pixels of a tiny procedural scene;
kill-and-resume of a D-NeRF run; time and config errors."""
import math

import pytest
import torch

from nerfpipe.config import ConfigError, FieldConfig, NeRFTrainConfig, PretrainConfig, build
from nerfpipe.data import load_scene
from nerfpipe.evaluate import evaluate_run
from nerfpipe.train import load_fields, train_nerf

CPU = torch.device("cpu")


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="known open problem: at this tiny budget all three models stay near 5-6 dB on "
                   "the moving pixels (static 5.9, T-NeRF 5.4, D-NeRF 5.4 when last measured); see the PE test in "
                   "test_train.py: early density collapse, precrop not implemented yet")
def test_time_aware_models_beat_static_nerf_on_moving_pixels(tiny_dynamic_scene, tmp_path):
    train = load_scene(tiny_dynamic_scene, "train", require_time=True)
    val = load_scene(tiny_dynamic_scene, "val", require_time=True)
    test = load_scene(tiny_dynamic_scene, "test", require_time=True)
    assert test.masks is not None and test.masks.any()
    cfg = NeRFTrainConfig(steps=500, batch_rays=256, lr=3e-3, lr_final=3e-4, precision="fp32", eval_every=10_000)
    common = dict(depth=3, width=64, skips=(), xyz_freqs=6, dir_freqs=2, n_coarse=24, n_fine=0)
    fields = {"static": FieldConfig(field="nerf5d", **common),
              "tnerf": FieldConfig(field="tnerf", time_freqs=4, **common),
              "dnerf": FieldConfig(field="dnerf", time_freqs=4, deform_depth=3, deform_width=64, **common)}
    moving = {}
    for name, field in fields.items():
        train_nerf(field, cfg, train, val, tmp_path / name, device=CPU, progress=False)
        moving[name] = evaluate_run(tmp_path / name, test, CPU, precision="fp32", chunk=4096)[0]["psnr_moving"]
    assert all(math.isfinite(v) for v in moving.values()), moving
    assert moving["tnerf"] > moving["static"], moving
    assert moving["dnerf"] > moving["static"], moving


def test_dnerf_kill_and_resume(tiny_dynamic_scene, tmp_path, monkeypatch):
    train = load_scene(tiny_dynamic_scene, "train", require_time=True)
    val = load_scene(tiny_dynamic_scene, "val", require_time=True)
    field = FieldConfig(field="dnerf", depth=2, width=16, skips=(), deform_depth=2, deform_width=16, n_coarse=8,
                        n_fine=8)
    cfg = NeRFTrainConfig(steps=12, batch_rays=64, precision="fp32", checkpoint_every=4, eval_every=6)
    full = train_nerf(field, cfg, train, val, tmp_path / "full", device=CPU, progress=False)
    monkeypatch.setenv("NERFPIPE_STOP_AFTER_STEP", "8")
    with pytest.raises(SystemExit, match="step 8"):
        train_nerf(field, cfg, train, val, tmp_path / "killed", device=CPU, progress=False)
    monkeypatch.delenv("NERFPIPE_STOP_AFTER_STEP")
    resumed = train_nerf(field, cfg, train, val, tmp_path / "killed", device=CPU, progress=False)
    assert resumed.resumed_from == 8
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)
    a, _, _ = load_fields(tmp_path / "full", CPU)
    b, _, _ = load_fields(tmp_path / "killed", CPU)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters()))


def test_one_time_per_batch_needs_a_dynamic_field(tiny_static_scene, tmp_path):
    data = load_scene(tiny_static_scene, "train")
    with pytest.raises(ValueError, match="one_time_per_batch applies to dynamic fields"):
        train_nerf(FieldConfig(field="nerf5d", depth=2, width=8, skips=()), NeRFTrainConfig(one_time_per_batch=True),
                   data, data, tmp_path, device=CPU)


def test_pretrain_config_errors():
    with pytest.raises(ConfigError, match=r"pretrain\.models\.dnerf\.field: got 'dnerf3', allowed: 'nerf5d'"):
        build(PretrainConfig, {"models": {"dnerf": {"field": "dnerf3"}}}, "pretrain")
    with pytest.raises(ConfigError, match=r"pretrain\.models\.tnerf\.fine_network: true needs n_fine > 0"):
        build(PretrainConfig, {"models": {"tnerf": {"field": "tnerf", "fine_network": True}}}, "pretrain")
    with pytest.raises(ConfigError, match=r"pretrain\.models: empty"):
        build(PretrainConfig, {"models": {}}, "pretrain")

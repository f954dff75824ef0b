"""Trainer: resume after a kill (only by the same params, data and code), non-finite losses, the validation
render's background, determinism, and PE beating raw inputs on a tiny procedural scene."""
import math
import shutil

import numpy as np
import pandas as pd
import pytest
import torch

import nerfpipe.training.trainer as train_mod
from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.image import metrics
from nerfpipe.nerf.pixel_samplers import OneFrameSampler, PixelSampler, RayBank
from nerfpipe.training.logs import read_series
from nerfpipe.training.trainer import STOP_AFTER_STEP_ENV, train_nerf

CPU = torch.device("cpu")
TINY = dict(depth=2, width=32, skips=(), n_coarse=12, n_fine=12)


def _data(scene, **kw):
    return load_scene(scene, "train", **kw), load_scene(scene, "val", **kw)


def _params(run_dir):
    model, _ = load_model(run_dir, CPU)
    return torch.cat([p.detach().flatten() for p in model.parameters()])


def test_killed_run_resumes_to_same_result(tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", fine_network=True, **TINY)
    cfg = NeRFTrainConfig(steps=20, batch_rays=64, precision="fp32", eval_every=10, checkpoint_every=5, log_every=5)
    full = train_nerf(field, cfg, train, val, tmp_path / "full", seed=0, log_dir=tmp_path / "full_logs", device=CPU,
                      progress=False)

    calls = {"n": 0}
    real_step = torch.optim.Adam.step

    def dying_step(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 13:   # killed during step 13: the last checkpoint is step 10
            raise KeyboardInterrupt
        return real_step(self, *a, **k)

    monkeypatch.setattr(torch.optim.Adam, "step", dying_step)
    with pytest.raises(KeyboardInterrupt):
        train_nerf(field, cfg, train, val, tmp_path / "killed", seed=0, log_dir=tmp_path / "killed_logs", device=CPU,
                   resume_dir=tmp_path / "ckpt", progress=False)
    monkeypatch.setattr(torch.optim.Adam, "step", real_step)
    assert torch.load(tmp_path / "ckpt" / "checkpoint.pt", weights_only=False)["step"] == 10
    # DVC deletes a stage's log outputs before it reruns it: the resumed run rebuilds them from the checkpoint
    shutil.rmtree(tmp_path / "killed_logs")
    resumed = train_nerf(field, cfg, train, val, tmp_path / "killed", seed=0, log_dir=tmp_path / "killed_logs",
                         device=CPU, resume_dir=tmp_path / "ckpt", progress=False)
    assert resumed.resumed_from == 10
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)
    assert torch.equal(_params(tmp_path / "killed"), _params(tmp_path / "full"))
    killed_log, full_log = read_series(tmp_path / "killed_logs", "train"), read_series(tmp_path / "full_logs", "train")
    assert killed_log["step"].tolist() == [5, 10, 15, 20]                       # no row lost or duplicated
    pd.testing.assert_frame_equal(killed_log.drop(columns="train_seconds"), full_log.drop(columns="train_seconds"))
    assert read_series(tmp_path / "killed_logs", "val")["step"].tolist() == [10, 20]


def _killed_at(field, cfg, train, val, out, ckpt, monkeypatch, step, **kw):
    monkeypatch.setenv(STOP_AFTER_STEP_ENV, str(step))
    with pytest.raises(SystemExit):
        train_nerf(field, cfg, train, val, out, seed=0, device=CPU, resume_dir=ckpt, progress=False, **kw)
    monkeypatch.delenv(STOP_AFTER_STEP_ENV)


def test_only_the_same_params_data_and_code_resume(tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", **TINY)
    cfg = NeRFTrainConfig(steps=8, batch_rays=32, precision="fp32", checkpoint_every=4, eval_every=100)
    run = lambda c=cfg, code="a", data=train: train_nerf(field, c, data, val, tmp_path / "out", seed=0, device=CPU,
                                                         resume_dir=tmp_path / "ckpt", code_version=code,
                                                         progress=False)
    _killed_at(field, cfg, train, val, tmp_path / "out", tmp_path / "ckpt", monkeypatch, 4, code_version="a")
    assert run(code="b").resumed_from == 0                       # other code: retrain from step 0
    _killed_at(field, cfg, train, val, tmp_path / "out", tmp_path / "ckpt", monkeypatch, 4, code_version="a")
    assert run(c=NeRFTrainConfig(steps=8, batch_rays=32, precision="fp32", checkpoint_every=4, eval_every=100,
                                 lr=1e-3)).resumed_from == 0     # other params
    _killed_at(field, cfg, train, val, tmp_path / "out", tmp_path / "ckpt", monkeypatch, 4, code_version="a")
    other = load_scene(tiny_static_scene, "train", white_background=False)
    assert run(data=other).resumed_from == 0                     # other data
    _killed_at(field, cfg, train, val, tmp_path / "out", tmp_path / "ckpt", monkeypatch, 4, code_version="a")
    assert run().resumed_from == 4                               # the same run resumes


def test_a_corrupt_latest_checkpoint_falls_back_to_the_previous_one(tiny_static_scene, tmp_path, monkeypatch,
                                                                   capsys):
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", **TINY)
    cfg = NeRFTrainConfig(steps=12, batch_rays=32, precision="fp32", checkpoint_every=4, eval_every=100)
    _killed_at(field, cfg, train, val, tmp_path / "out", tmp_path / "ckpt", monkeypatch, 8)
    latest = tmp_path / "ckpt" / "checkpoint.pt"
    latest.write_bytes(latest.read_bytes()[: latest.stat().st_size // 2])          # truncated mid-write
    resumed = train_nerf(field, cfg, train, val, tmp_path / "out", seed=0, device=CPU, resume_dir=tmp_path / "ckpt",
                         progress=False)
    assert resumed.resumed_from == 4
    assert f"checkpoint {latest} is unreadable" in capsys.readouterr().out
    full = train_nerf(field, cfg, train, val, tmp_path / "full", seed=0, device=CPU, progress=False)
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)


def test_non_finite_loss_names_step_and_knob_and_keeps_finite_checkpoint(tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    real_render = train_mod.NeRFModel.render_rays
    calls = {"n": 0}

    def poisoned(self, *a, **k):
        out = real_render(self, *a, **k)
        calls["n"] += 1
        if calls["n"] == 7:
            out["coarse"]["rgb"] = out["coarse"]["rgb"] * float("nan")
        return out

    monkeypatch.setattr(train_mod.NeRFModel, "render_rays", poisoned)
    cfg = NeRFTrainConfig(steps=10, batch_rays=32, precision="fp32", checkpoint_every=3, eval_every=100)
    with pytest.raises(FloatingPointError, match=r"at step 7 of nerf5d .*lower train_static\.train\.lr"):
        train_nerf(FieldConfig(field="nerf5d", **TINY), cfg, train, val, tmp_path / "out", seed=0, device=CPU,
                   resume_dir=tmp_path / "ckpt", lr_param="train_static.train.lr", progress=False)
    state = torch.load(tmp_path / "ckpt" / "checkpoint.pt", weights_only=False)
    assert state["step"] == 6
    assert all(torch.isfinite(v).all() for v in state["model"]["coarse"].values())
    assert not (tmp_path / "out" / "model.pt").exists()


def test_validation_renders_on_the_data_background(tiny_static_scene, tmp_path):
    # on black-background data the logged validation PSNR must compare black composites with black ground truth
    train, val = _data(tiny_static_scene, white_background=False)
    cfg = NeRFTrainConfig(steps=2, batch_rays=32, precision="fp32", eval_every=100)
    summary = train_nerf(FieldConfig(field="nerf5d", **TINY), cfg, train, val, tmp_path, seed=0, device=CPU,
                         progress=False)
    model, _ = load_model(tmp_path, CPU)
    from nerfpipe.nerf.cameras import get_rays
    psnrs = []
    for i in range(cfg.eval_views):
        o, d = get_rays(val.H, val.W, val.focal, torch.from_numpy(val.poses[i]))
        rgb = model.render_image(o, d, near=val.near, far=val.far, white_background=False, precision="fp32",
                                 chunk=4096)["rgb"].numpy()
        psnrs.append(metrics.psnr(rgb, val.images[i]))
    assert summary.final_val_psnr == pytest.approx(float(np.mean(psnrs)), abs=1e-9)
    assert summary.precision == "fp32"


def test_auto_precision_is_resolved_and_recorded(tiny_static_scene, tmp_path):
    from nerfpipe.core.runtime import resolve_precision
    train, val = _data(tiny_static_scene)
    cfg = NeRFTrainConfig(steps=2, batch_rays=32, precision="auto", eval_every=100)
    summary = train_nerf(FieldConfig(field="nerf5d", **TINY), cfg, train, val, tmp_path, seed=0, device=CPU,
                         progress=False)
    assert summary.precision == resolve_precision("auto", CPU) != "auto"


def test_same_params_and_seed_give_the_same_numbers(tiny_static_scene, tiny_dynamic_scene, tmp_path):
    # bf16 autocast on every available thread: the configuration whose threads once gave different losses
    from nerfpipe.core.runtime import configure_runtime
    configure_runtime()
    cases = [(FieldConfig(field="nerf5d", depth=2, width=32, skips=(), n_coarse=24, n_fine=0,
                          point_sampler="occupancy", grid_resolution=16), _data(tiny_static_scene)),
             (FieldConfig(field="dnerf", depth=2, width=32, skips=(), time_freqs=4, deform_depth=2, deform_width=32,
                          deform_skips=(), n_coarse=24, n_fine=0, point_sampler="occupancy", grid_resolution=16),
              _data(tiny_dynamic_scene, require_time=True))]
    cfg = NeRFTrainConfig(steps=40, batch_rays=256, precision="bf16", eval_every=20, grid_update_every=8)
    for k, (field, (train, val)) in enumerate(cases):
        runs = [train_nerf(field, cfg, train, val, tmp_path / f"{k}_{r}", seed=3, device=CPU, progress=False)
                for r in range(3)]
        assert len({r.final_val_psnr for r in runs}) == 1, [r.final_val_psnr for r in runs]
        first = _params(tmp_path / f"{k}_0")
        assert all(torch.equal(first, _params(tmp_path / f"{k}_{r}")) for r in (1, 2))


def test_random_background_trains_on_recomposited_targets_and_resumes_to_the_same_weights(
        tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    assert (train.alpha < 1).any()                # the scene has clear pixels whose target the background changes
    field = FieldConfig(field="nerf5d", **TINY)
    cfg = NeRFTrainConfig(steps=12, batch_rays=64, precision="fp32", eval_every=100, checkpoint_every=4,
                          background="random")
    full = train_nerf(field, cfg, train, val, tmp_path / "full", seed=0, device=CPU, progress=False)
    scene = train_nerf(field, NeRFTrainConfig(**{**cfg.__dict__, "background": "scene"}), train, val,
                       tmp_path / "scene", seed=0, device=CPU, progress=False)
    assert not torch.equal(_params(tmp_path / "full"), _params(tmp_path / "scene"))
    assert math.isfinite(full.final_val_psnr) and math.isfinite(scene.final_val_psnr)
    _killed_at(field, cfg, train, val, tmp_path / "killed", tmp_path / "ckpt", monkeypatch, 6)
    resumed = train_nerf(field, cfg, train, val, tmp_path / "killed", seed=0, device=CPU,
                         resume_dir=tmp_path / "ckpt", progress=False)
    assert 0 < resumed.resumed_from < cfg.steps
    assert torch.equal(_params(tmp_path / "killed"), _params(tmp_path / "full"))   # the background draws resumed too


def test_pixel_sampler_modes(tiny_dynamic_scene):
    data = load_scene(tiny_dynamic_scene, "train")
    bank = RayBank.from_scene(data, CPU)
    assert bank.alpha is None               # only a random-background run recomposites, so only it holds the alpha
    assert RayBank.from_scene(data, CPU, with_alpha=True).alpha.shape == (bank.n_pixels,)
    gen = torch.Generator().manual_seed(0)
    mixed = PixelSampler(bank.n_pixels, 256, gen).sample()
    assert bank.times[mixed].unique().numel() > 5            # one batch mixes many frames and times
    one = OneFrameSampler(bank.n_frames, bank.height * bank.width, 256, gen).sample()
    assert bank.times[one].unique().numel() == 1
    # the bank's layout: pixel p is frame p // (H W), row (p % HW) // W, column p % W
    p = 2 * data.H * data.W + 3 * data.W + 5
    assert int(bank.frame[p]) == 2
    torch.testing.assert_close(bank.rgb[p], torch.from_numpy(data.images[2, 3, 5]))


def test_static_field_rejects_dynamic_flags(tiny_static_scene, tmp_path):
    train, val = _data(tiny_static_scene)
    with pytest.raises(ValueError, match="needs a dynamic scene"):
        train_nerf(FieldConfig(field="tnerf", time_freqs=2, **TINY), NeRFTrainConfig(steps=1), train, val, tmp_path,
                   seed=0, device=CPU)


@pytest.mark.slow
def test_pe_beats_no_pe_on_tiny_scene(tiny_static_scene, tmp_path):
    # The report's finding "PE matters": same field, same occupancy sampler, same seed and steps, held-out views.
    train, val = _data(tiny_static_scene)
    test = load_scene(tiny_static_scene, "test")
    cfg = NeRFTrainConfig(steps=600, batch_rays=256, lr=4e-3, lr_final=4e-4, precision="fp32", eval_every=1000,
                          grid_update_every=8)
    from nerfpipe.evaluation.scoring import evaluate_run
    scores = {}
    for kind in ("nerf5d", "nerf5d_nope"):
        field = FieldConfig(field=kind, depth=3, width=64, skips=(), xyz_freqs=6, n_coarse=48, n_fine=0,
                            point_sampler="occupancy", grid_resolution=32)
        train_nerf(field, cfg, train, val, tmp_path / kind, seed=0, device=CPU, progress=False)
        scores[kind] = evaluate_run(tmp_path / kind, test, CPU, precision="fp32", chunk=4096)[0]["psnr"]
    assert math.isfinite(scores["nerf5d"]) and scores["nerf5d"] > scores["nerf5d_nope"] + 0.5, scores


def test_a_run_stops_after_its_patience_of_collapsed_evaluations_and_resumes_stopped(tiny_static_scene, tmp_path):
    """Every evaluation below collapse_opacity counts; `stop_collapsed_after` in a row stop the run at that
    evaluation's step, with a model, a checkpoint and `stopped_at`; a resume from that checkpoint trains no further.
    A threshold of 1.0 makes every held-out render (opacity < 1) count as collapsed; 0.0 makes none count."""
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", **TINY)
    base = dict(steps=20, batch_rays=32, precision="fp32", eval_every=3, checkpoint_every=100, log_every=5)
    stop = NeRFTrainConfig(**base, collapse_opacity=1.0, stop_collapsed_after=2)
    summary = train_nerf(field, stop, train, val, tmp_path / "stop", seed=0, device=CPU, progress=False,
                         resume_dir=tmp_path / "ckpt")
    assert summary.stopped_at == 6 and summary.steps == 20
    assert summary.final_val_opacity < 1.0
    assert load_model(tmp_path / "stop", CPU)[1]["step"] == 6
    checkpoint = torch.load(tmp_path / "ckpt" / "checkpoint.pt", weights_only=False)
    assert checkpoint["step"] == 6                        # the stop is saved, so a rerun does not train on
    again = train_nerf(field, stop, train, val, tmp_path / "again", seed=0, device=CPU, progress=False,
                       resume_dir=tmp_path / "ckpt")
    assert again.resumed_from == 6 and again.stopped_at == 6
    assert torch.equal(_params(tmp_path / "again"), _params(tmp_path / "stop"))
    for cfg in (NeRFTrainConfig(**base, collapse_opacity=1.0, stop_collapsed_after=0),     # never stops
                NeRFTrainConfig(**base, collapse_opacity=0.0, stop_collapsed_after=2)):    # nothing is collapsed
        full = train_nerf(field, cfg, train, val, tmp_path / f"full{cfg.stop_collapsed_after}", seed=0, device=CPU,
                          progress=False)
        assert full.stopped_at == 0 and load_model(tmp_path / f"full{cfg.stop_collapsed_after}", CPU)[1]["step"] == 20

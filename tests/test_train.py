"""Trainer: resume after a kill, non-finite losses, and PE beating raw inputs on a tiny procedural scene."""
import math

import pytest
import torch

import nerfpipe.train as train_mod
from nerfpipe.config import FieldConfig, NeRFTrainConfig
from nerfpipe.data import load_scene
from nerfpipe.train import RaySampler, RayBank, load_fields, train_nerf

CPU = torch.device("cpu")
TINY = dict(depth=2, width=32, skips=(), n_coarse=12, n_fine=12)


def _data(scene):
    return load_scene(scene, "train"), load_scene(scene, "val")


def _params(run_dir):
    coarse, fine, _ = load_fields(run_dir, CPU)
    return torch.cat([p.flatten() for m in (coarse, fine) if m is not None for p in m.parameters()])


def test_killed_run_resumes_to_same_result(tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", fine_network=True, **TINY)
    cfg = NeRFTrainConfig(steps=20, batch_rays=64, precision="fp32", eval_every=10, checkpoint_every=5, log_every=5)
    full = train_nerf(field, cfg, train, val, tmp_path / "full", log_dir=tmp_path / "full_logs", device=CPU,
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
        train_nerf(field, cfg, train, val, tmp_path / "killed", log_dir=tmp_path / "killed_logs", device=CPU,
                   progress=False)
    monkeypatch.setattr(torch.optim.Adam, "step", real_step)
    assert torch.load(tmp_path / "killed" / "checkpoint.pt", weights_only=False)["step"] == 10
    resumed = train_nerf(field, cfg, train, val, tmp_path / "killed", log_dir=tmp_path / "killed_logs", device=CPU,
                         progress=False)
    assert resumed.resumed_from == 10
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)
    assert torch.equal(_params(tmp_path / "killed"), _params(tmp_path / "full"))
    steps = [int(l.split("\t")[0]) for l in (tmp_path / "killed_logs" / "train.tsv").read_text().splitlines()[1:]]
    assert steps == [5, 10, 15, 20]


def test_changed_params_do_not_resume_a_stale_checkpoint(tiny_static_scene, tmp_path):
    train, val = _data(tiny_static_scene)
    field = FieldConfig(field="nerf5d", **TINY)
    train_nerf(field, NeRFTrainConfig(steps=4, batch_rays=32, precision="fp32"), train, val, tmp_path, device=CPU,
               progress=False)
    again = train_nerf(field, NeRFTrainConfig(steps=4, batch_rays=32, precision="fp32", lr=1e-3), train, val,
                       tmp_path, device=CPU, progress=False)
    assert again.resumed_from == 0


def test_non_finite_loss_names_step_and_keeps_finite_checkpoint(tiny_static_scene, tmp_path, monkeypatch):
    train, val = _data(tiny_static_scene)
    real_render = train_mod.render_rays
    calls = {"n": 0}

    def poisoned(*a, **k):
        out = real_render(*a, **k)
        calls["n"] += 1
        if calls["n"] == 7:
            out["coarse"]["rgb"] = out["coarse"]["rgb"] * float("nan")
        return out

    monkeypatch.setattr(train_mod, "render_rays", poisoned)
    cfg = NeRFTrainConfig(steps=10, batch_rays=32, precision="fp32", checkpoint_every=3, eval_every=100)
    with pytest.raises(FloatingPointError, match="at step 7 of nerf5d"):
        train_nerf(FieldConfig(field="nerf5d", **TINY), cfg, train, val, tmp_path, device=CPU, progress=False)
    state = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert state["step"] == 6
    assert all(torch.isfinite(v).all() for v in state["coarse"].values())


def test_sampler_modes(tiny_dynamic_scene):
    data = load_scene(tiny_dynamic_scene, "train")
    bank = RayBank.from_scene(data, CPU)
    gen = torch.Generator().manual_seed(0)
    mixed = RaySampler(bank, 256, gen).sample()
    assert bank.times[mixed].unique().numel() > 5            # one batch mixes many frames and times
    one = RaySampler(bank, 256, gen, one_frame_per_batch=True).sample()
    assert bank.times[one].unique().numel() == 1
    weights = torch.zeros(bank.rays_o.shape[0])
    weights[:10] = 1.0
    assert int(RaySampler(bank, 256, gen, weights=weights).sample().max()) < 10
    with pytest.raises(ValueError, match="one per training pixel"):
        RaySampler(bank, 8, gen, weights=torch.ones(3))


def test_static_field_rejects_dynamic_flags(tiny_static_scene, tmp_path):
    train, val = _data(tiny_static_scene)
    with pytest.raises(ValueError, match="needs a dynamic scene"):
        train_nerf(FieldConfig(field="tnerf", **TINY), NeRFTrainConfig(steps=1), train, val, tmp_path, device=CPU)


@pytest.mark.slow
def test_pe_beats_no_pe_on_tiny_scene(tiny_static_scene, tmp_path):
    # The report's finding "PE matters": same field, same occupancy sampler, same seed and steps, held-out views.
    train, val = _data(tiny_static_scene)
    test = load_scene(tiny_static_scene, "test")
    cfg = NeRFTrainConfig(steps=600, batch_rays=256, lr=4e-3, lr_final=4e-4, precision="fp32", eval_every=1000,
                          grid_update_every=8)
    from nerfpipe.evaluate import evaluate_run
    scores = {}
    for kind in ("nerf5d", "nerf5d_nope"):
        field = FieldConfig(field=kind, depth=3, width=64, skips=(), xyz_freqs=6, n_coarse=48, n_fine=0,
                            sampler="occupancy", grid_resolution=32)
        train_nerf(field, cfg, train, val, tmp_path / kind, device=CPU, progress=False)
        scores[kind] = evaluate_run(tmp_path / kind, test, CPU, precision="fp32", chunk=4096)[0]["psnr"]
    assert math.isfinite(scores["nerf5d"]) and scores["nerf5d"] > scores["nerf5d_nope"] + 0.5, scores

"""Fine-tuning in process: a run killed after a checkpoint resumes to the same weights and the same scores at
every evaluation step (init_from, the MSE sampler with a refreshed map, the evaluation hook's results)."""
import pytest
import torch

from nerfpipe.config.finetune import FinetuneEvalConfig, FinetuneTrainConfig, MSEMapConfig
from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.guided.finetune import finetune_run
from nerfpipe.nerf.pixel_samplers import MSEKnobs
from nerfpipe.training.trainer import train_nerf
from tests.resume_utils import stopped_then_resumed

CPU = torch.device("cpu")


def test_a_killed_mse_finetuning_run_resumes_to_the_same_weights_and_scores(tiny_dynamic_scene, tmp_path,
                                                                            monkeypatch):
    train = load_scene(tiny_dynamic_scene, "train", require_time=True)
    val = load_scene(tiny_dynamic_scene, "val", require_time=True)
    test = load_scene(tiny_dynamic_scene, "test", require_time=True)
    field = FieldConfig(field="dnerf", depth=2, width=16, skips=(), time_freqs=4, deform_depth=2, deform_width=16,
                        deform_skips=(), n_coarse=16, grid_resolution=8)
    train_nerf(field, NeRFTrainConfig(steps=6, batch_rays=64, precision="fp32", eval_every=6, grid_update_every=2),
               train, val, tmp_path / "pretrained", seed=0, device=CPU, progress=False)
    weights = torch.rand(len(train) * train.H * train.W, generator=torch.Generator().manual_seed(3))
    cfg = FinetuneTrainConfig(batch_rays=64, precision="fp32", log_every=2, checkpoint_every=3, chunk=1024,
                              grid_update_every=2)
    evals = FinetuneEvalConfig(precision="fp32", chunk=1024)
    run = lambda name: finetune_run(tmp_path / "pretrained", "mse", cfg, evals, (9, 15), train, val, test,
                                    tmp_path / name, seed=1, device=CPU, resume_dir=tmp_path / f"{name}_ckpt",
                                    knobs=MSEKnobs(refresh_every=4), maps={"weights": weights},
                                    mse_map=MSEMapConfig(patch=4, precision="fp32", chunk=1024), progress=False)
    full, full_scores = run("full")
    # stopped after the step-9 evaluation and the step-8 map refresh
    resumed, resumed_scores = stopped_then_resumed(lambda: run("killed"), monkeypatch, 12)
    assert full.resumed_from == 6 and resumed.resumed_from == 12
    assert resumed_scores.keys() == full_scores.keys() == {9, 15}
    for step, scores in full_scores.items():
        for key in ("psnr", "ssim", "psnr_moving", "ssim_moving"):
            assert resumed_scores[step][key] == pytest.approx(scores[key], abs=1e-6), (step, key)
    a, _ = load_model(tmp_path / "full", CPU)
    b, _ = load_model(tmp_path / "killed", CPU)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters()))

"""Fine-tuning in process: a run killed after a checkpoint resumes to the same weights and keeps the same model at
every evaluation step (init_from, the MSE sampler with a refreshed map, the snapshot hook's state)."""
import torch

from nerfpipe.config.finetune import FinetuneTrainConfig, MSEMapConfig
from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model, snapshot_file
from nerfpipe.guided.finetune import finetune_run
from nerfpipe.nerf.pixel_samplers import MSEKnobs
from nerfpipe.training.trainer import train_nerf
from tests.resume_utils import model_tensors, stopped_then_resumed

CPU = torch.device("cpu")


def _weights(path):
    model, info = load_model(path, CPU)
    return info["step"], model_tensors(model.state_dict())


def test_a_killed_mse_finetuning_run_resumes_to_the_same_weights_and_snapshots(tiny_dynamic_scene, tmp_path,
                                                                               monkeypatch):
    train = load_scene(tiny_dynamic_scene, "train", require_time=True)
    val = load_scene(tiny_dynamic_scene, "val", require_time=True)
    field = FieldConfig(field="dnerf", depth=2, width=16, skips=(), time_freqs=4, deform_depth=2, deform_width=16,
                        deform_skips=(), n_coarse=16, grid_resolution=8)
    train_nerf(field, NeRFTrainConfig(steps=6, batch_rays=64, precision="fp32", eval_every=6, grid_update_every=2),
               train, val, tmp_path / "pretrained", seed=0, device=CPU, progress=False)
    weights = torch.rand(len(train) * train.H * train.W, generator=torch.Generator().manual_seed(3))
    cfg = FinetuneTrainConfig(batch_rays=64, precision="fp32", log_every=2, checkpoint_every=3, chunk=1024,
                              grid_update_every=2)
    run = lambda name: finetune_run(tmp_path / "pretrained", "mse", cfg, (9, 15), train, val, tmp_path / name,
                                    seed=1, device=CPU, resume_dir=tmp_path / f"{name}_ckpt",
                                    knobs=MSEKnobs(refresh_every=4), maps={"weights": weights},
                                    mse_map=MSEMapConfig(patch=4, precision="fp32", chunk=1024), progress=False)
    full, full_clocks = run("full")
    # stopped after the step-9 snapshot and the step-8 map refresh: the step-9 snapshot comes from the checkpoint
    resumed, resumed_clocks = stopped_then_resumed(lambda: run("killed"), monkeypatch, 12)
    assert full.resumed_from == 6 and resumed.resumed_from == 12
    assert list(full_clocks) == list(resumed_clocks) == [9, 15]
    for step in (9, 15):
        a_step, a = _weights(snapshot_file(tmp_path / "full", step))
        b_step, b = _weights(snapshot_file(tmp_path / "killed", step))
        assert a_step == b_step == step and all(torch.equal(p, q) for p, q in zip(a, b)), step
    _, early = _weights(snapshot_file(tmp_path / "full", 9))
    _, last = _weights(snapshot_file(tmp_path / "full", 15))
    _, final = _weights(tmp_path / "full")
    assert not all(torch.equal(p, q) for p, q in zip(early, last))     # a snapshot is its step's model
    assert all(torch.equal(p, q) for p, q in zip(last, final))         # the last snapshot is the final model

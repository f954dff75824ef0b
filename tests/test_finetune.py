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


def test_a_region_marks_the_crop_square_as_the_moving_part_of_real_frames():
    from nerfpipe.pipeline.evaluate import region_masks
    masks = region_masks(2, 10, 20, (0.5, 0.25), 4)          # centre (5, 5): rows 3..6, columns 3..6
    assert masks.shape == (2, 10, 20) and masks.sum() == 2 * 16
    rows, cols = masks[1].nonzero()
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (3, 6, 3, 6)
    edge = region_masks(1, 10, 20, (1.0, 1.0), 4)[0]          # kept inside the frame
    rows, cols = edge.nonzero()
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (6, 9, 16, 19)


def test_a_region_must_be_a_row_and_a_column_inside_the_frame():
    import pytest

    from nerfpipe.config.finetune import EvalFinetuneConfig
    from nerfpipe.core.params import ConfigError, load_section
    base = {"precision": "auto", "chunk": 64, "max_views": 0, "frame": 0, "crop": 48, "perceptual": []}
    assert load_section(EvalFinetuneConfig, "eval_finetune", {"eval_finetune": {**base, "region": []}}).region == ()
    for bad in ([0.5], [0.5, 1.5]):
        with pytest.raises(ConfigError, match=r"eval_finetune\.region: got .*give \[\] or \[row, column\]"):
            load_section(EvalFinetuneConfig, "eval_finetune", {"eval_finetune": {**base, "region": bad}})

"""Reliability end to end through `dvc repro`: a training stage SIGKILLed once it has a checkpoint resumes from it
and reaches the uninterrupted run's numbers (static, dynamic, fine-tuning), and a bad param stops the pipeline at
check_params, before any training. (Cache restore after a whole run: tests/test_pipeline_full.py.)

Bit-for-bit equality of a resumed run is the in-process tests' claim (tests/test_train.py, test_dynamic.py,
test_occupancy.py, test_fit2d.py, test_finetune.py: same weights, scores to 1e-6). Here the killed stage is rerun
in a copy of the repo that ran it uninterrupted, so both sides start from the same bits (data, pretrained model,
weight map), and under MKL_CBWR=AVX2,STRICT, which importing nerfpipe sets (MKL's own AVX-512 path is not
run-to-run reproducible; README, "Known limitations"). Comparing against a second repo without the pin failed
twice (CI and here, the same numbers): its pretraining had taken the other MKL path, and 540 fine-tuning steps of
a tiny fp32 model turned that into 0.024 SSIM. Set up this way, the resumed runs matched their uninterrupted
runs within WEIGHT_TOLERANCE in all four runs of the file here (to the bit in the one whose output was read:
weight difference 0, same PSNR). The PSNR tolerance stays loose (it catches a restarted learning-rate schedule:
measured on nerf3d resumed at step 28, 0.80 dB); the weights (and a fine-tuning run's models kept at each
evaluation step) must match to WEIGHT_TOLERANCE, which a lost optimiser state or random stream would break.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import torch
import yaml

from nerfpipe.data.models import FINETUNE_FILE, snapshot_file
from tests.pipeline_utils import copy_repo, dvc, edit_params, env_for, ran_stages, tiny_params

pytestmark = pytest.mark.slow

RESUME_TOLERANCE_DB = 0.5                                     # see the module's note
WEIGHT_TOLERANCE = 1e-3                                       # largest relative difference of any weight tensor


def _longer(p):
    """Tiny params, with training long enough to be killed after its first checkpoint."""
    tiny_params(p)
    for stage in ("train_static", "pretrain"):
        p[stage]["train"].update(steps=60, checkpoint_every=4, eval_every=30)
    p["finetune"]["eval_at"] = [3.0, 10.0]                          # 180 and 600 steps after 60 of pretraining
    p["finetune"]["train"].update(checkpoint_every=10, log_every=10)


def _kill_after_checkpoint(repo, target, checkpoint):
    """Rerun ``target`` (`dvc repro --force --single-item`), SIGKILL its whole process group as soon as
    ``checkpoint`` exists; the step of that checkpoint."""
    proc = subprocess.Popen([sys.executable, "-m", "dvc", "repro", "--force", "--single-item", "--no-run-cache",
                             target], cwd=repo, env=env_for(repo),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    while not checkpoint.is_file():                               # poll the output, no fixed wait
        assert proc.poll() is None, f"{target} ended before writing {checkpoint}"
        assert time.monotonic() < deadline, f"no checkpoint {checkpoint} after 300 s"
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return torch.load(checkpoint, weights_only=False)["step"]


def _forget_lock(repo, stage):
    lock = yaml.safe_load((repo / "dvc.lock").read_text())
    del lock["stages"][stage]
    (repo / "dvc.lock").write_text(yaml.safe_dump(lock, sort_keys=False))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The three stages run without interruption: what the killed runs must reproduce."""
    repo = copy_repo(tmp_path_factory.mktemp("reference") / "repo")
    edit_params(repo, _longer)
    dvc(repo, "repro", "train_static@nerf3d-0", "pretrain@dnerf-0", "finetune_mse@dnerf-0-0")
    return repo


@pytest.mark.parametrize("stage, run, checkpoint", [
    ("train_static@nerf3d-0", "runs/train_static/nerf3d-0", "checkpoints/train_static/nerf3d-0/checkpoint.pt"),
    ("pretrain@dnerf-0", "runs/pretrain/dnerf-0", "checkpoints/pretrain/dnerf-0/checkpoint.pt"),
    ("finetune_mse@dnerf-0-0", "runs/finetune/dnerf-mse-from0-0", "checkpoints/finetune/dnerf-mse-from0-0/checkpoint.pt"),
])
def test_a_sigkilled_training_stage_resumes_to_the_uninterrupted_result(tmp_path, reference, stage, run, checkpoint):
    repo = tmp_path / "repo"
    shutil.copytree(reference, repo, symlinks=True)           # the same inputs, bit for bit
    killed_at = _kill_after_checkpoint(repo, stage, repo / checkpoint)
    _forget_lock(repo, stage)                                   # or DVC checks the old outputs out of its cache
    resumed = dvc(repo, "repro", "--no-run-cache", stage)
    assert f"resuming from {checkpoint} at step {killed_at}" in resumed.stdout
    assert ran_stages(resumed.stdout) == [stage]
    ours, theirs = (json.loads((r / run / "summary.json").read_text()) for r in (repo, reference))
    # an uninterrupted run starts where it starts (0; a fine-tuning run at the end of its pretraining)
    assert ours["resumed_from"] == killed_at > theirs["start_step"] == theirs["resumed_from"]
    assert ours["steps"] == theirs["steps"] and ours["samples_per_ray"] > 0
    a, b = (torch.load(r / run / "model.pt", weights_only=False)["model"]["coarse"] for r in (repo, reference))
    weight_change = max(float((a[k] - b[k]).norm() / b[k].norm().clamp_min(1e-12)) for k in a)
    print(f"{stage} killed at step {killed_at}: final PSNR {ours['final_val_psnr']:.6f} against "
          f"{theirs['final_val_psnr']:.6f} uninterrupted; largest relative weight difference {weight_change:.2e}")
    assert ours["final_val_psnr"] == pytest.approx(theirs["final_val_psnr"], abs=RESUME_TOLERANCE_DB), killed_at
    assert weight_change < WEIGHT_TOLERANCE, killed_at
    if stage.startswith("finetune"):    # the models kept at each evaluation step (the one before the kill included)
        mine, ref = (json.loads((r / run / FINETUNE_FILE).read_text()) for r in (repo, reference))
        assert list(mine["steps"]) == list(ref["steps"]) == ["180", "600"]
        for step in ref["steps"]:
            a, b = (torch.load(snapshot_file(r / run, int(step)), weights_only=False)["model"]["coarse"]
                    for r in (repo, reference))
            change = max(float((a[k] - b[k]).norm() / b[k].norm().clamp_min(1e-12)) for k in a)
            assert change < WEIGHT_TOLERANCE, (step, killed_at)


def test_a_bad_param_stops_dvc_repro_before_any_training(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    edit_params(repo, lambda p: (tiny_params(p), p["finetune"]["mse"].update(models=["xnerf"])))
    res = dvc(repo, "repro", check=False)
    assert res.returncode != 0
    assert ran_stages(res.stdout, with_check=True) == ["check_params"]
    assert ("stage check_params: error: finetune.mse.models[0]: 'xnerf' is not a pretrained model (pretrain.models); "
            "defined: tnerf, dnerf") in res.stderr + res.stdout
    assert not (repo / "runs").exists()

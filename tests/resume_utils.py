"""Train a run straight through and the same run killed after a checkpoint then resumed (kill-and-resume tests)."""
from __future__ import annotations

import pytest
import torch

from nerfpipe.train import STOP_AFTER_STEP_ENV, train_nerf

CPU = torch.device("cpu")


def full_and_resumed(field, cfg, train, val, tmp_path, monkeypatch, stop_after: int, seed: int = 0):
    """(uninterrupted summary, resumed summary); the runs are in tmp_path / "full" and tmp_path / "killed"."""
    full = train_nerf(field, cfg, train, val, tmp_path / "full", seed=seed, device=CPU, progress=False,
                      resume_dir=tmp_path / "full_ckpt")
    monkeypatch.setenv(STOP_AFTER_STEP_ENV, str(stop_after))
    with pytest.raises(SystemExit, match=f"step {stop_after}"):
        train_nerf(field, cfg, train, val, tmp_path / "killed", seed=seed, device=CPU, progress=False,
                   resume_dir=tmp_path / "killed_ckpt")
    monkeypatch.delenv(STOP_AFTER_STEP_ENV)
    resumed = train_nerf(field, cfg, train, val, tmp_path / "killed", seed=seed, device=CPU, progress=False,
                         resume_dir=tmp_path / "killed_ckpt")
    assert resumed.resumed_from == stop_after
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)
    return full, resumed

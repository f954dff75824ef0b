"""Train a run straight through and the same run killed after a checkpoint then resumed (kill-and-resume tests)."""
from __future__ import annotations

import pytest
import torch

from nerfpipe.training.trainer import STOP_AFTER_STEP_ENV, train_nerf

CPU = torch.device("cpu")


def model_tensors(state) -> list[torch.Tensor]:
    """Every tensor of a nested model state (networks and occupancy grid), in a fixed order."""
    if torch.is_tensor(state):
        return [state]
    return [t for k in sorted(state) for t in model_tensors(state[k])] if isinstance(state, dict) else []


def stopped_then_resumed(run, monkeypatch, stop_after: int):
    """Call ``run()`` with training stopped after the checkpoint of step ``stop_after``, then again: its result."""
    monkeypatch.setenv(STOP_AFTER_STEP_ENV, str(stop_after))
    with pytest.raises(SystemExit, match=f"step {stop_after}"):
        run()
    monkeypatch.delenv(STOP_AFTER_STEP_ENV)
    return run()


def full_and_resumed(field, cfg, train, val, tmp_path, monkeypatch, stop_after: int, seed: int = 0):
    """(uninterrupted summary, resumed summary); the runs are in tmp_path / "full" and tmp_path / "killed"."""
    run = lambda name: train_nerf(field, cfg, train, val, tmp_path / name, seed=seed, device=CPU, progress=False,
                                  resume_dir=tmp_path / f"{name}_ckpt")
    full = run("full")
    resumed = stopped_then_resumed(lambda: run("killed"), monkeypatch, stop_after)
    assert resumed.resumed_from == stop_after
    assert resumed.final_val_psnr == pytest.approx(full.final_val_psnr, abs=1e-6)
    return full, resumed

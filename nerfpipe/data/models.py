"""A trained NeRF model as one file (``model.pt``: its field config, step, weights, grid and optimiser state), the
run summary beside it and (fine-tuning) the model at every evaluation step; read by fine-tuning and evaluation,
written by the trainer."""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch

from nerfpipe.config.nerf import FieldConfig
from nerfpipe.core.files import atomic_torch_save
from nerfpipe.nerf.model import NeRFModel, SpeedOptions, build_model

MODEL_FILE = "model.pt"
SUMMARY_FILE = "summary.json"     # the training run's cost and state (timings: kept out of model.pt)
FINETUNE_FILE = "finetune.json"   # a fine-tuning run's sampler, costs and clocks at each snapshot, for its evaluation
SNAPSHOTS_DIR = "snapshots"       # a fine-tuning run's model at each evaluation step (weights and grid, no optimiser)


def snapshot_file(run_dir: str | Path, step: int) -> Path:
    """Where a fine-tuning run keeps its model of ``step``: a model file :func:`load_model` reads."""
    return Path(run_dir) / SNAPSHOTS_DIR / f"step_{step}.pt"


def config_to_dict(cfg: FieldConfig) -> dict:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()}


def config_from_dict(d: dict) -> FieldConfig:
    return FieldConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})


def save_model(model: NeRFModel, path: str | Path, *, step: int, optimizer: dict | None = None) -> None:
    """The trained model (and its optimiser state, for fine-tuning) as one file; written atomically."""
    if not model.all_finite():
        raise FloatingPointError(f"non-finite weights at step {step}; not writing them to {path}")
    save_weights(model.cfg, model.state_dict(), path, step=step, optimizer=optimizer)


def save_weights(cfg: FieldConfig, weights: dict, path: str | Path, *, step: int, optimizer: dict | None = None
                 ) -> None:
    """A model file from a field config and a state dict (a snapshot taken during training); written atomically."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    atomic_torch_save({"field_config": config_to_dict(cfg), "step": step, "model": weights, "optimizer": optimizer},
                      path)


def load_model(run: str | Path, device: torch.device, speed: SpeedOptions = SpeedOptions()
               ) -> tuple[NeRFModel, dict]:
    """A model file (or a run folder holding ``model.pt``) -> (model, {"step", "optimizer", "path"})."""
    path = Path(run)
    if path.is_dir():
        path = path / MODEL_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no trained model (did the training stage run?)")
    try:
        state = torch.load(path, map_location=device, weights_only=False)
        cfg = config_from_dict(state["field_config"])
    except Exception as exc:  # a truncated or foreign file: name it
        raise ValueError(f"{path}: not a nerfpipe model file ({type(exc).__name__}: {exc})") from exc
    model = build_model(cfg, device, speed)
    model.load_state_dict(state["model"])
    return model, {"step": state["step"], "optimizer": state.get("optimizer"), "path": path}



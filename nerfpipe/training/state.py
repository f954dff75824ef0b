"""What a training run carries across a kill: the step it reached, its training seconds, named counters and a
snapshot of its step logs (:class:`TrainState`), saved with the state dicts of its networks, optimiser and schedule
and the states of its random generators, so that the resumed run continues bit for bit. Shared by the NeRF trainer
and the 2D fit."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import torch

from nerfpipe.training.checkpoints import ResumeStore


@dataclass
class TrainState:
    """The part of a run that is not a state dict. ``step`` counts what the trainer's loop counts (optimiser steps
    for a NeRF, epochs for the 2D fit); ``log_files`` is a :meth:`nerfpipe.training.logs.RunLog.snapshot`."""
    step: int = 0
    train_seconds: float = 0.0
    counters: dict[str, float] = field(default_factory=dict)
    log_files: dict[str, str] | None = None

    def save(self, store: ResumeStore, stateful: Mapping[str, Any], generators: Mapping[str, torch.Generator],
             extra: Mapping[str, Any] | None = None) -> None:
        """One checkpoint: this state, ``stateful``'s state dicts (model, optimiser, schedule...), the generators'
        states and torch's global generator, and ``extra`` (hooks, samplers)."""
        store.save({"step": self.step, "train_seconds": self.train_seconds, "counters": dict(self.counters),
                    "log_files": self.log_files, "torch_rng": torch.get_rng_state(),
                    "generators": {name: g.get_state() for name, g in generators.items()},
                    **{name: obj.state_dict() for name, obj in stateful.items()}, "extra": dict(extra or {})})

    @classmethod
    def resume(cls, store: ResumeStore, stateful: Mapping[str, Any], generators: Mapping[str, torch.Generator]
               ) -> tuple["TrainState", dict] | None:
        """Load the newest good checkpoint of ``store`` into ``stateful`` and ``generators``: (state, extra), or None
        when there is nothing to resume."""
        saved = store.load()
        if saved is None:
            return None
        for name, obj in stateful.items():
            obj.load_state_dict(saved[name])
        for name, g in generators.items():
            g.set_state(saved["generators"][name])
        torch.set_rng_state(saved["torch_rng"])
        return cls(saved["step"], saved["train_seconds"], dict(saved["counters"]), saved["log_files"]), saved["extra"]

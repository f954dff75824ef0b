"""Where a training stage's run ``<member>-<seed>`` keeps its files (shared by training and evaluation)."""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

# Resume checkpoints of unfinished runs: git- and DVC-ignored scratch beside the outputs (nerfpipe.checkpoints).
CHECKPOINT_ROOT = Path("checkpoints")


def run_name(name: str, seed: int) -> str:
    """The folder / metrics name of one run: ``<member>-<seed>`` (member names hold no '-')."""
    return f"{name}-{seed}"


@dataclass(frozen=True)
class RunLayout:
    """The files of run ``run`` of training stage ``stage``."""
    stage: str
    run: str

    @classmethod
    def of(cls, stage: str, name: str, seed: int) -> "RunLayout":
        return cls(stage, run_name(name, seed))

    @property
    def out(self) -> Path:           # model.pt, summary.json (a DVC output)
        return Path("runs") / self.stage / self.run

    @property
    def logs(self) -> Path:          # DVCLive logs (a DVC output, plotted by dvc plots)
        return Path("logs") / self.stage / self.run

    @property
    def resume(self) -> Path:        # resume checkpoints (ignored scratch; deleted when the run has finished)
        return CHECKPOINT_ROOT / self.stage / self.run

    def drop_resume(self) -> None:
        """Delete the resume checkpoints once the outputs are written (and empty parents of the scratch folder)."""
        shutil.rmtree(self.resume, ignore_errors=True)
        for parent in (self.resume.parent, CHECKPOINT_ROOT):
            if parent.is_dir() and not any(parent.iterdir()):
                parent.rmdir()

"""Step-wise training logs through DVCLive, DVC's own logger, in the layout `dvc plots` reads:
``<folder>/plots/metrics/<series>/<name>.tsv`` (columns ``step`` and ``<name>``). No ``metrics.json`` summary is
written: the pipeline's metrics are the evaluation stages' files under ``metrics/``, and a summary inside a plots
folder breaks ``dvc plots show`` of that folder.

The folder is a DVC output of the training stage, and DVC deletes a stage's outputs before it reruns it; so a resume
checkpoint carries a snapshot of the folder (:meth:`RunLog.snapshot`), and a resumed run restores it and continues
with ``Live(resume=True)`` instead of losing or duplicating its curve. :func:`read_series` reads a log back (the
figures and the time-to-PSNR table).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd

PLOTS = Path("plots") / "metrics"


class RunLog:
    """A run's logs in ``folder``; ``restore`` is a :meth:`snapshot` to continue from (a resumed run)."""

    def __init__(self, folder: str | Path, restore: dict[str, str] | None = None):
        from dvclive import Live
        self.folder = Path(folder)
        if restore is not None:
            shutil.rmtree(self.folder, ignore_errors=True)
            for rel, text in restore.items():
                path = self.folder / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(text)
        # the pipeline declares its plots and metrics in dvc.yaml itself, and experiments are DVC's (`dvc exp run`)
        self.live = Live(str(self.folder), resume=restore is not None, report=None, save_dvc_exp=False, dvcyaml=None)
        # Live opens the DVC repo to look for experiments; with the two options above it never needs it again, and an
        # open repo leaves git pack files to the interpreter's shutdown (a screen of "Exception ignored" lines).
        repo = getattr(self.live, "_dvc_repo", None)
        if repo is not None:
            repo.close()

    def log(self, step: int, series: str, **values: float) -> None:
        """One row of ``series`` (e.g. "train", "val") at ``step``: one value per metric."""
        self.live.step = int(step)
        for name, value in values.items():
            self.live.log_metric(f"{series}/{name}", float(value))

    def snapshot(self) -> dict[str, str]:
        """Every file of the folder as text, for a resume checkpoint."""
        return {str(p.relative_to(self.folder)): p.read_text() for p in sorted(self.folder.rglob("*")) if p.is_file()}


def read_series(folder: str | Path, series: str) -> pd.DataFrame:
    """The metrics of ``series`` logged in ``folder``, one column each, joined on ``step``."""
    frames = [pd.read_csv(p, sep="\t")[["step", p.stem]] for p in sorted((Path(folder) / PLOTS / series).glob("*.tsv"))]
    if not frames:
        raise FileNotFoundError(f"{Path(folder) / PLOTS / series}: no logged metrics (did the training stage run?)")
    out = frames[0]
    for f in frames[1:]:
        out = out.merge(f, on="step", how="outer")
    return out.sort_values("step").reset_index(drop=True)


def has_series(folder: str | Path, series: str) -> bool:
    return any((Path(folder) / PLOTS / series).glob("*.tsv"))

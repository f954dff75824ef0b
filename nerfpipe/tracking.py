"""Step-wise training logs as plain TSV, the layout `dvc plots show` reads with ``x: step``.

A plain TSV rather than DVCLive: DVCLive pulls nvidia-ml-py and a git-ops stack into a CPU install and writes the
same kind of TSV; our stages declare the files as plots in dvc.yaml themselves.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path


class StepLog:
    """Rows ``{step, <columns>...}`` appended to a TSV. ``rows`` are kept in memory so that a resume checkpoint can
    carry them: DVC deletes a stage's log outputs before it reruns the stage, and a resumed run rewrites its curve
    up to the checkpoint from ``restore(rows)`` instead of losing or duplicating it."""

    def __init__(self, path: str | Path, columns: list[str], rows: list[list[str]] | None = None):
        self.path = Path(path)
        self.columns = ["step", *columns]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rows: list[list[str]] = []
        self.restore(rows or [])

    def restore(self, rows: list[list[str]]) -> None:
        self.rows = [list(r) for r in rows]
        with self.path.open("w", newline="") as fh:
            writer = csv.writer(fh, delimiter="\t")
            writer.writerow(self.columns)
            writer.writerows(self.rows)

    def log(self, step: int, **values: float) -> None:
        unknown = set(values) - set(self.columns)
        if unknown:
            raise KeyError(f"{self.path}: unknown columns {sorted(unknown)}; declared: {self.columns[1:]}")
        row = [str(step)] + [_fmt(values.get(c, math.nan)) for c in self.columns[1:]]
        self.rows.append(row)
        with self.path.open("a", newline="") as fh:
            csv.writer(fh, delimiter="\t").writerow(row)


def _fmt(v: float) -> str:
    v = float(v)
    return "nan" if math.isnan(v) else f"{v:.6g}"


def read_log(path: str | Path):
    import pandas as pd
    return pd.read_csv(path, sep="\t")

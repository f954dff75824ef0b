"""Step-wise training logs as plain TSV, the layout `dvc plots show` reads with ``x: step``.

A plain TSV rather than DVCLive: DVCLive pulls nvidia-ml-py and a git-ops stack into a CPU install and writes the
same kind of TSV; our stages declare the files as plots in dvc.yaml themselves.
"""
from __future__ import annotations

import csv
import math
from pathlib import Path


class StepLog:
    """Append rows ``{step, <columns>...}`` to a TSV. ``resume_from_step`` truncates rows past a checkpoint's step,
    so a resumed run continues its curve instead of duplicating it."""

    def __init__(self, path: str | Path, columns: list[str], resume_from_step: int | None = None):
        self.path = Path(path)
        self.columns = ["step", *columns]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        kept: list[list[str]] = []
        if resume_from_step is not None and self.path.is_file():
            with self.path.open(newline="") as fh:
                reader = csv.reader(fh, delimiter="\t")
                header = next(reader, None)
                if header == self.columns:
                    kept = [row for row in reader if row and int(row[0]) <= resume_from_step]
        with self.path.open("w", newline="") as fh:
            writer = csv.writer(fh, delimiter="\t")
            writer.writerow(self.columns)
            writer.writerows(kept)

    def log(self, step: int, **values: float) -> None:
        unknown = set(values) - set(self.columns)
        if unknown:
            raise KeyError(f"{self.path}: unknown columns {sorted(unknown)}; declared: {self.columns[1:]}")
        row = [str(step)] + [_fmt(values.get(c, math.nan)) for c in self.columns[1:]]
        with self.path.open("a", newline="") as fh:
            csv.writer(fh, delimiter="\t").writerow(row)


def _fmt(v: float) -> str:
    v = float(v)
    return "nan" if math.isnan(v) else f"{v:.6g}"


def read_log(path: str | Path):
    import pandas as pd
    return pd.read_csv(path, sep="\t")

"""What the report reads: the folders of tables, per-run metrics, step logs, figures and the capacity choice (the
pipeline hands over its own, :func:`nerfpipe.pipeline.report.report_inputs`)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from nerfpipe.core.files import read_json


@dataclass(frozen=True)
class Inputs:
    tables: Path
    metrics: Path
    logs: Path
    figures: Path
    capacity: Path

    def table(self, name: str) -> pd.DataFrame | None:
        path = self.tables / f"{name}.csv"
        return pd.read_csv(path) if path.is_file() else None

    def runs(self, group: str) -> pd.DataFrame:
        """Per-run metrics files of a group as rows."""
        rows = [read_json(p) for p in sorted((self.metrics / group).glob("*.json"))]
        return pd.DataFrame(rows)

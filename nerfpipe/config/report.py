"""Config of the report stage: presentation and the verdicts' own rule, so changing it reruns nothing but the
report."""
from __future__ import annotations

from dataclasses import dataclass

from nerfpipe.core.params import spec


@dataclass(frozen=True)
class ReportConfig:
    dpi: int = spec(110, lo=30, hi=600)                 # of the report's own figures (reports/figures/overview/)
    figure_width: float = spec(9.0, lo=2.0, hi=40.0)    # inches
    psnr_levels: tuple[float, ...] = (15.0, 18.0, 20.0, 22.0)   # of the time-to-PSNR table (dB)
    # a claim about the moving part is judged only where its baseline's moving-pixel PSNR reaches this on every seed
    moving_floor_db: float = spec(15.0, lo=0.0, hi=100.0)

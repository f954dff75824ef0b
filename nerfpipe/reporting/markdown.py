"""Markdown for the report: numbers as text, tables of a frame's columns (mean ± std over seeds), speed ratios."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from nerfpipe.image.metrics import metric_of


def _fmt(v, digits=2) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "n/a"
    if f.is_integer() and abs(f) >= 100:
        return f"{int(f):,}"
    return f"{f:.{digits}f}"


def column_digits(column: str) -> int:
    """Decimals of a column: the metric registry's for a metric (``ssim_moving``: SSIM's), else 2."""
    try:
        return metric_of(column).digits
    except KeyError:
        return 2


def markdown_table(df: pd.DataFrame, columns: list[str], digits: dict[str, int] | None = None,
                   pm: tuple[str, ...] = ()) -> str:
    """A markdown table of ``columns``; a column named in ``pm`` is shown as "mean ± std" from ``<col>_std``.
    ``digits`` overrides :func:`column_digits`."""
    digits = digits or {}
    cols = [c for c in columns if c in df.columns]
    digits = {c: digits.get(c, column_digits(c)) for c in cols}
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.to_dict("records"):
        cells = []
        for c in cols:
            cell = _fmt(row[c], digits[c])
            std = row.get(f"{c}_std")
            if c in pm and std is not None and not (isinstance(std, float) and math.isnan(std)):
                cell += f" ± {_fmt(std, digits[c])}"
            cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ratio_phrase(slow_seconds: float, fast_seconds: float, subject: str = "") -> str:
    """"2.4x faster" when the first time is the larger one, "1.3x slower" otherwise (never "0.8x faster")."""
    if fast_seconds <= 0 or slow_seconds <= 0 or math.isnan(fast_seconds) or math.isnan(slow_seconds):
        return "speed not comparable"
    ratio = slow_seconds / fast_seconds
    word = "faster" if ratio >= 1 else "slower"
    return f"{max(ratio, 1 / ratio):.1f}x {word}{subject}"

"""The one figure style of the reports: matplotlib without a display (Agg), the default resolution, and saving a
figure (its folder made, the figure closed)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 110


def save(fig, out: str | Path, dpi: int = DPI) -> None:
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)

"""What the reproduced report measured, as data: its Table 1 (its claims are :mod:`.claims`).

Source: "NeRF Project Report" (T. Sun, P. Wang, H. Ning, Peking University), ``../shared/seed/000_6ad12731723acd75.txt``
beside the checkout. Its Table 1 PSNRs use 10 log10(255^2 / MSE) on [0, 1] images, 48.13 dB above the standard
PSNR (``nerfpipe.image.metrics.REPORT_PSNR_OFFSET_DB``).
"""
from __future__ import annotations

from dataclasses import dataclass

from nerfpipe.image.metrics import REPORT_PSNR_OFFSET_DB

SOURCE = "shared/seed/000_6ad12731723acd75.txt"   # beside the checkout; no link: reports/ sits at two depths


@dataclass(frozen=True)
class Table1Row:
    layers: int
    width: int
    freqs: int
    pe: bool
    psnr_report: float            # as printed (peak 255 on [0, 1] data)

    @property
    def psnr(self) -> float:      # standard PSNR (peak 1)
        return self.psnr_report - REPORT_PSNR_OFFSET_DB


# Table 1 of the report, "PSNR results of separate models ... trained on a single image", keyed by the names our
# ablate2d configs use for the same rows.
TABLE1 = {
    "l3": Table1Row(3, 1024, 10, True, 78.5557),
    "l4": Table1Row(4, 1024, 10, True, 79.7047),
    "l5": Table1Row(5, 1024, 10, True, 80.081),
    "w64": Table1Row(4, 64, 10, True, 73.7507),
    "w256": Table1Row(4, 256, 10, True, 76.7787),
    "f2": Table1Row(4, 1024, 2, True, 73.5915),
    "f5": Table1Row(4, 1024, 5, True, 76.5248),
    "nope": Table1Row(4, 1024, 10, False, 72.3555),
}
TABLE1_NO_PE_DROP_DB = 7.35       # "The removal of positional embedding has the most significant effect, with a drop
                                  # of 7.35 in PSNR" (Sec. 2)

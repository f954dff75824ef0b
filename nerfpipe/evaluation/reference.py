"""What the reproduced report says, as data: its Table 1 and its claims, with where each comes from.

Source: "NeRF Project Report" (T. Sun, P. Wang, H. Ning, Peking University), ``../shared/seed/000_6ad12731723acd75.txt``
beside the checkout. Its Table 1 PSNRs use 10 log10(255^2 / MSE) on [0, 1] images, 48.13 dB above the standard
PSNR (``nerfpipe.metrics.REPORT_PSNR_OFFSET_DB``).
"""
from __future__ import annotations

from dataclasses import dataclass

from nerfpipe.image.metrics import REPORT_PSNR_OFFSET_DB

SOURCE = "../shared/seed/000_6ad12731723acd75.txt"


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


@dataclass(frozen=True)
class Claim:
    section: str
    quote: str


CLAIMS = {
    "2d_capacity": Claim("Sec. 2", "With more layers, more dimensions, larger frequency and with positional "
                                   "embedding, we obtain better results."),
    "2d_no_pe": Claim("Sec. 2", "The removal of positional embedding has the most significant effect, with a drop "
                                "of 7.35 in PSNR."),
    "static_pe": Claim("Sec. 3.2", "if the 3D coordinates are directly used ... without using high-frequency "
                                   "positional encoding, the rendered view will be too smooth and lose many detailed "
                                   "geometric structures and textures"),
    "static_dirs": Claim("Sec. 3.2", "using or not using the viewing direction as an additional input makes no "
                                     "significant difference when there is no specular reflection."),
    "dynamic": Claim("Sec. 4.2", "Time-NeRF performs better than D-NeRF in PSNR and SSIM."),
    "mse_psnr": Claim("Sec. 5", "Our method performs worse than anchor method in terms of PSNR."),
    "mse_detail": Claim("Sec. 5", "Our method shows better perspective quality, especially for details."),
    "delta_psnr": Claim("Sec. 6.3", "our method shows 0.2 improvement in PSNR and steady increasement in SSIM"),
    "delta_sharper": Claim("Sec. 6.3", "we could see our method obtain better details in shovel part which is also "
                                       "the moving part"),
}

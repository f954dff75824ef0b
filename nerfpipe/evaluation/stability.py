"""What became of a stability probe (a short run with its learning rate scaled): the one rule that names an outcome."""
from __future__ import annotations

import math

OUTCOMES = ("diverged", "collapsed", "stalled", "trained")


def outcome(diverged_at: int | None, final_val_opacity: float, final_val_psnr: float, background_psnr: float, *,
            collapse_opacity: float, stall_db: float) -> str:
    """``diverged``: the loss went non-finite (at step ``diverged_at``); ``collapsed``: the held-out views' mean
    opacity is below ``collapse_opacity`` (the field renders only the background); ``stalled``: its PSNR is less than
    ``stall_db`` above the background's alone; ``trained`` otherwise. A non-finite score counts as the failure it
    hides (an opacity or PSNR of NaN is not a trained run)."""
    if diverged_at is not None:
        return "diverged"
    if not final_val_opacity >= collapse_opacity:           # NaN too
        return "collapsed"
    if not final_val_psnr >= background_psnr + stall_db:
        return "stalled"
    return "trained"


def background_psnr(images, white_background: bool) -> float:
    """Mean PSNR of an empty field (the background colour alone) on ``images`` (N, H, W, 3)."""
    from nerfpipe.image import metrics
    background = 1.0 if white_background else 0.0
    scores = [metrics.psnr(v * 0 + background, v) for v in images]
    return float(sum(scores) / len(scores)) if scores else math.nan

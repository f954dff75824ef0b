"""Right-sizing ("model no more than a scene needs"): of candidate model sizes trained for one short budget, the one
with the fewest parameters whose validation PSNR is within ``capacity.tolerance_db`` of the best; and the metrics
record of one candidate. Which members train the choice is the pipeline's (:mod:`nerfpipe.pipeline.members`)."""
from __future__ import annotations

from typing import Mapping

import pandas as pd

from nerfpipe.config.nerf import FieldConfig
from nerfpipe.data.models import config_to_dict


def choose(candidates: pd.DataFrame, tolerance_db: float) -> dict:
    """The row with the fewest ``params`` among those with ``psnr`` >= best - ``tolerance_db`` (ties: faster)."""
    best = float(candidates["psnr"].max())
    good = candidates[candidates["psnr"] >= best - tolerance_db]
    return good.sort_values(["params", "train_seconds"]).iloc[0].to_dict()


def candidate_record(group: str, candidate: str, field: FieldConfig, scores: Mapping, summary, steps: int) -> dict:
    """The metrics file of one candidate: scores on the validation views, size, speed and the field it trained."""
    keep = ("psnr", "ssim", "params", "render_seconds_per_view", "eval_peak_rss_mb")
    return {"group": group, "candidate": candidate, **{k: scores[k] for k in keep if k in scores},
            "train_seconds": summary.train_seconds, "ms_per_step": summary.ms_per_step,
            "samples_per_ray": summary.samples_per_ray, "steps": steps, "train_peak_rss_mb": summary.peak_rss_mb,
            "field_config": config_to_dict(field)}

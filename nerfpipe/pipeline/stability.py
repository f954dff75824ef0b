"""The stability stages as the pipeline runs them ("test stability where methods fail"): a short run of a training
member with its learning rate scaled, and whether it diverged, collapsed or stalled. Only the metrics file is kept."""
from __future__ import annotations

import dataclasses
import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from nerfpipe.config.nerf import MemberRun, StabilityConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluation import stability
from nerfpipe.pipeline import paths
from nerfpipe.training.trainer import train_nerf


@dataclass(frozen=True)
class StabilityRun:
    member: MemberRun
    probe: StabilityConfig


def stability_name(member: str, lr_scale: float) -> str:
    return f"{member}-x{lr_scale:g}"


def stability_probe(group: str, member_name: str, lr_scale: float, cfg: StabilityRun) -> dict:
    """A short run of a training member with its learning rate (and final rate) times ``lr_scale``, scored on
    ``nerf.train.eval_views`` validation views at ``stability.eval_resolution`` (0: the scene's); writes
    ``metrics/stability/<member>-x<scale>.json`` with the outcome (:func:`nerfpipe.evaluation.stability.outcome`)."""
    member, probe = cfg.member, cfg.probe
    scene = paths.scene_dir(group)
    train_cfg = dataclasses.replace(member.train, steps=probe.steps, lr=member.train.lr * lr_scale,
                                    lr_final=member.train.lr_final * lr_scale, eval_every=probe.steps,
                                    checkpoint_every=10 ** 9, stop_collapsed_after=0)
    dynamic = member.field.dynamic
    train = load_split(member.data, scene, "train", dynamic=dynamic)
    val_data = (dataclasses.replace(member.data, resolution=probe.eval_resolution) if probe.eval_resolution
                else member.data)
    val = load_split(val_data, scene, "val", dynamic=dynamic, max_frames=train_cfg.eval_views)
    result = {"member": member_name, "group": group, "lr_scale": lr_scale, "lr": train_cfg.lr, "steps": probe.steps,
              "diverged_at": None}
    with tempfile.TemporaryDirectory() as work:     # the model itself is not kept: only what became of it
        try:
            summary = train_nerf(member.field, train_cfg, train, val, work, seed=probe.seed, device=pick_device(),
                                 log_dir=Path(work) / "curves", lr_param=f"{group} lr", progress=False)
            result.update(final_val_psnr=summary.final_val_psnr, final_val_opacity=summary.final_val_opacity,
                          grid_fallbacks=summary.grid_fallbacks, train_seconds=summary.train_seconds)
        except FloatingPointError as exc:
            step = re.search(r"at step (\d+)", str(exc))
            result.update(diverged_at=int(step.group(1)) if step else -1, final_val_psnr=math.nan,
                          final_val_opacity=math.nan, grid_fallbacks=math.nan)
    result["background_psnr"] = stability.background_psnr(val.images[:train_cfg.eval_views], val.white_background)
    result["outcome"] = stability.outcome(result["diverged_at"], result["final_val_opacity"],
                                          result["final_val_psnr"], result["background_psnr"],
                                          collapse_opacity=member.train.collapse_opacity,
                                          stall_db=probe.stall_db)
    result["peak_rss_mb"] = peak_rss_mb()
    write_json(result, paths.metrics_file("stability", stability_name(member_name, lr_scale)))
    return result

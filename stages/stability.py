"""Stage stability_<group>@<member>-<scale>: a short run of a training member (train_static.variants or
pretrain.models) with its learning rate times <scale>, recording whether it diverged (non-finite loss, at which
step), collapsed (renders only the background) or stalled (no better than the background), into
metrics/stability/<member>-x<scale>.json."""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from nerfpipe import metrics
from nerfpipe.cli import stage_main
from nerfpipe.config import ConfigError, load_section
from nerfpipe.config.nerf import TRAINING_GROUPS, MemberRun, StabilityConfig, member_run
from nerfpipe.data.from_config import load_split
from nerfpipe.runtime import pick_device
from nerfpipe.train import train_nerf
from nerfpipe.utils import peak_rss_mb, write_json



@dataclass(frozen=True)
class StabilityRun:
    member: MemberRun
    probe: StabilityConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    ap.add_argument("--member", required=True)
    ap.add_argument("--lr-scale", type=float, required=True)
    return ap


def configure(params, args) -> StabilityRun:
    g = TRAINING_GROUPS[args.group]
    member = member_run(params, g.stage, g.members, args.member, g.data_key, g.families)
    if member.field is None:
        raise ConfigError(f"stability.{args.group}: {args.member!r} is `model: auto`; a stability probe needs a "
                          f"member with a field of its own")
    return StabilityRun(member,
                        load_section(StabilityConfig, "stability", params, keys=("steps", "seed", "collapse_opacity",
                                                                                  "stall_db")))


def run(cfg: StabilityRun, args) -> None:
    scene = TRAINING_GROUPS[args.group].scene
    member, probe = cfg.member, cfg.probe
    train_cfg = dataclasses.replace(member.train, steps=probe.steps, lr=member.train.lr * args.lr_scale,
                                    lr_final=member.train.lr_final * args.lr_scale, eval_every=probe.steps,
                                    checkpoint_every=10 ** 9)
    dynamic = member.field.dynamic
    train = load_split(member.data, scene, "train", dynamic=dynamic)
    val = load_split(member.data, scene, "val", dynamic=dynamic, max_frames=train_cfg.eval_views)
    name = f"{args.member}-x{args.lr_scale:g}"
    result = {"member": args.member, "group": args.group, "lr_scale": args.lr_scale, "lr": train_cfg.lr,
              "steps": probe.steps, "diverged_at": None}
    with tempfile.TemporaryDirectory() as work:     # the model itself is not kept: only what became of it
        try:
            summary = train_nerf(member.field, train_cfg, train, val, work, seed=probe.seed, device=pick_device(),
                                 log_dir=Path(work) / "logs", lr_param=f"{args.group} lr", progress=False)
            result.update(final_val_psnr=summary.final_val_psnr, final_val_opacity=summary.final_val_opacity,
                          grid_fallbacks=summary.grid_fallbacks, train_seconds=summary.train_seconds)
        except FloatingPointError as exc:
            step = re.search(r"at step (\d+)", str(exc))
            result.update(diverged_at=int(step.group(1)) if step else -1, final_val_psnr=math.nan,
                          final_val_opacity=math.nan, grid_fallbacks=math.nan)
    # what an empty field scores on the same views: the background alone
    views = val.images[:train_cfg.eval_views]
    background = 1.0 if val.white_background else 0.0
    result["background_psnr"] = float(sum(metrics.psnr(v * 0 + background, v) for v in views) / len(views))
    if result["diverged_at"] is not None:
        result["outcome"] = "diverged"
    elif result["final_val_opacity"] < probe.collapse_opacity:
        result["outcome"] = "collapsed"
    elif result["final_val_psnr"] < result["background_psnr"] + probe.stall_db:
        result["outcome"] = "stalled"
    else:
        result["outcome"] = "trained"
    result["peak_rss_mb"] = peak_rss_mb()
    write_json(result, Path("metrics/stability") / f"{name}.json")
    print(f"stability {name}: " + json.dumps(result))


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage stability_<group>@<member>-<scale>: a short run of a training member (train_static.variants or
pretrain.models) with its learning rate times <scale>, recording whether it diverged (non-finite loss, at which
step), collapsed (renders only the background) or stalled (no better than the background), into
metrics/stability/<member>-x<scale>.json."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config.nerf import TRAINING_GROUPS, StabilityConfig, member_run
from nerfpipe.core.params import ConfigError, load_section
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.stability import StabilityRun, stability_name, stability_probe


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    ap.add_argument("--member", required=True)
    ap.add_argument("--lr-scale", type=float, required=True)
    return ap


def configure(params, args) -> StabilityRun:
    member = member_run(params, args.group, args.member)
    if member.field is None:
        raise ConfigError(f"stability.{args.group}: {args.member!r} is `model: auto`; a stability probe needs a "
                          f"member with a field of its own")
    return StabilityRun(member, load_section(StabilityConfig, "stability", params,
                                             keys=("steps", "seed", "stall_db", "eval_resolution")))


def run(cfg: StabilityRun, args) -> None:
    result = stability_probe(args.group, args.member, args.lr_scale, cfg)
    print(f"stability {stability_name(args.member, args.lr_scale)}: " + json.dumps(result))


if __name__ == "__main__":
    stage_main(parser, configure, run)

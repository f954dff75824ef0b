"""Stage train_static@<member>-<seed> / pretrain@<member>-<seed>: train one member of a training group (report
Sec. 3: a static NeRF variant; Sec. 4: a T-NeRF or D-NeRF) on its scene, into runs/<stage>/<member>-<seed>/."""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from nerfpipe.config.nerf import TRAINING_GROUPS, MemberRun, member_run
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.members import train_member


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    ap.add_argument("--member", required=True, help="a key of train_static.variants or pretrain.models")
    ap.add_argument("--seed", type=int, required=True)
    return ap


def configure(params, args) -> MemberRun:
    return member_run(params, args.group, args.member)


def run(cfg: MemberRun, args) -> None:
    summary = train_member(args.group, args.member, args.seed, cfg)
    print(f"{TRAINING_GROUPS[args.group].stage}@{args.member}-{args.seed}: " + json.dumps(asdict(summary)))


if __name__ == "__main__":
    stage_main(parser, configure, run)

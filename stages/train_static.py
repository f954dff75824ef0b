"""Stage train_static@<variant>-<seed>: train one static NeRF variant (report Sec. 3) on data/scenes/static."""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from nerfpipe.cli import stage_main
from nerfpipe.config.nerf import STATIC_FIELDS, MemberRun, member_run
from nerfpipe.train import train_member


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--variant", required=True, help="a key of train_static.variants")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--scene", default="data/scenes/static")
    return ap


def configure(params, args) -> MemberRun:
    return member_run(params, "train_static", "variants", args.variant, "data.static", STATIC_FIELDS)


def run(cfg: MemberRun, args) -> None:
    summary = train_member("train_static", args.variant, args.seed, cfg.field, cfg.train, cfg.data, args.scene,
                           lr_param="train_static.train.lr")
    print(f"train_static@{args.variant}-{args.seed}: " + json.dumps(asdict(summary)))


if __name__ == "__main__":
    stage_main(parser, configure, run)

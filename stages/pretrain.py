"""Stage pretrain@<model>-<seed>: train one dynamic model (report Sec. 4: T-NeRF or D-NeRF) on data/scenes/dynamic."""
from __future__ import annotations

import argparse
import json
from dataclasses import asdict

from nerfpipe.cli import stage_main
from nerfpipe.config.nerf import DYNAMIC_FIELDS, MemberRun, member_run
from nerfpipe.train import train_member


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--model", required=True, help="a key of pretrain.models")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> MemberRun:
    return member_run(params, "pretrain", "models", args.model, "data.dynamic", DYNAMIC_FIELDS)


def run(cfg: MemberRun, args) -> None:
    summary = train_member("pretrain", args.model, args.seed, cfg.field, cfg.train, cfg.data, args.scene,
                           lr_param="pretrain.train.lr")
    print(f"pretrain@{args.model}-{args.seed}: " + json.dumps(asdict(summary)))


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage train_static@<variant>: train one static NeRF variant (report Sec. 3) on data/scenes/static."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config import ConfigError, StaticSceneConfig, TrainStaticConfig, load_params, load_section
from nerfpipe.data.from_config import load_split
from nerfpipe.train import train_nerf
from nerfpipe.utils import pick_device


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--variant", required=True, help="a key of train_static.variants")
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/static")
    ap.add_argument("--out", default="runs/static")
    ap.add_argument("--logs", default="logs/train_static")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    cfg = load_section(TrainStaticConfig, "train_static", params)
    if args.variant not in cfg.variants:
        raise ConfigError(f"train_static.variants.{args.variant}: no such variant; defined: {', '.join(cfg.variants)}")
    data_cfg = load_section(StaticSceneConfig, "data.static", params)
    train = load_split(data_cfg, args.scene, "train")
    val = load_split(data_cfg, args.scene, "val", max_frames=cfg.train.eval_views)
    summary = train_nerf(cfg.variants[args.variant], cfg.train, train, val, f"{args.out}/{args.variant}",
                         log_dir=f"{args.logs}/{args.variant}", device=pick_device())
    print(f"train_static@{args.variant}: " + json.dumps(summary.__dict__))


if __name__ == "__main__":
    main()

"""Stage train_static@<variant>: train one static NeRF variant (report Sec. 3) on data/scenes/static."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config import StaticSceneConfig, TrainStaticConfig, load_params, load_section
from nerfpipe.pipeline import pick_member, train_member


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
    field = pick_member(cfg.variants, args.variant, "train_static.variants")
    data_cfg = load_section(StaticSceneConfig, "data.static", params)
    summary = train_member(args.variant, field, cfg.train, data_cfg, args.scene, args.out, args.logs)
    print(f"train_static@{args.variant}: " + json.dumps(summary.__dict__))


if __name__ == "__main__":
    main()

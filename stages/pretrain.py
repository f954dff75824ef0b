"""Stage pretrain@<model>: train one dynamic model (report Sec. 4: T-NeRF or D-NeRF) on data/scenes/dynamic."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config import DynamicSceneConfig, PretrainConfig, load_params, load_section
from nerfpipe.pipeline import pick_member, train_member


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--model", required=True, help="a key of pretrain.models")
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    ap.add_argument("--out", default="runs/pretrain")
    ap.add_argument("--logs", default="logs/pretrain")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    cfg = load_section(PretrainConfig, "pretrain", params)
    field = pick_member(cfg.models, args.model, "pretrain.models")
    data_cfg = load_section(DynamicSceneConfig, "data.dynamic", params)
    summary = train_member(args.model, field, cfg.train, data_cfg, args.scene, args.out, args.logs)
    print(f"pretrain@{args.model}: " + json.dumps(summary.__dict__))


if __name__ == "__main__":
    main()

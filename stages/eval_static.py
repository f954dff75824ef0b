"""Stage eval_static: test-view PSNR/SSIM of every static variant into metrics/static/<variant>.json and
reports/tables/static.csv; training curves, ground truth beside each variant, turntable GIF of the best."""
from __future__ import annotations

import argparse

from nerfpipe.config import EvalConfig, StaticSceneConfig, TrainStaticConfig, load_params, load_section
from nerfpipe.pipeline import evaluate_group


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/static")
    ap.add_argument("--runs", default="runs/static")
    ap.add_argument("--logs", default="logs/train_static")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    cfg = load_section(TrainStaticConfig, "train_static", params)
    evaluate_group("static", cfg.variants, cfg.train.precision, load_section(EvalConfig, "eval_static", params),
                   load_section(StaticSceneConfig, "data.static", params), args.scene, args.runs, args.logs,
                   title="Static NeRF")


if __name__ == "__main__":
    main()

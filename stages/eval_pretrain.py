"""Stage eval_pretrain: test-frame PSNR/SSIM (whole, moving and static pixels) of T-NeRF and D-NeRF into
metrics/pretrain/<model>.json and reports/tables/pretrain.csv; PSNR curves, a test frame per model, time GIFs."""
from __future__ import annotations

import argparse

from nerfpipe.config import DynamicSceneConfig, EvalConfig, PretrainConfig, load_params, load_section
from nerfpipe.pipeline import evaluate_group


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    ap.add_argument("--runs", default="runs/pretrain")
    ap.add_argument("--logs", default="logs/pretrain")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    cfg = load_section(PretrainConfig, "pretrain", params)
    evaluate_group("pretrain", cfg.models, cfg.train.precision, load_section(EvalConfig, "eval_pretrain", params),
                   load_section(DynamicSceneConfig, "data.dynamic", params), args.scene, args.runs, args.logs,
                   title="Dynamic NeRF (pretrain)")


if __name__ == "__main__":
    main()

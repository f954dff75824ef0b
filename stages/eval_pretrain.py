"""Stage eval_pretrain: test-frame PSNR/SSIM (whole, moving and static pixels) of every pretrained run (model x
seed) into metrics/pretrain/<run>.json, reports/tables/pretrain.csv (mean and std over seeds) and figures under
reports/figures/pretrain/."""
from __future__ import annotations

import argparse

from nerfpipe.cli import stage_main
from nerfpipe.config.nerf import GroupEval, group_eval
from nerfpipe.group_eval import evaluate_group


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> GroupEval:
    return group_eval(params, "pretrain", "models", "eval_pretrain", "data.dynamic")


def run(cfg: GroupEval, args) -> None:
    evaluate_group("pretrain", "pretrain", cfg.names, cfg.seeds, cfg.eval, cfg.data, args.scene, dynamic=True,
                   title="Dynamic NeRF (pretrain)")


if __name__ == "__main__":
    stage_main(parser, configure, run)

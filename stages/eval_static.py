"""Stage eval_static: test-view PSNR/SSIM of every static run (variant x seed) into metrics/static/<run>.json,
reports/tables/static.csv (mean and std over seeds) and figures under reports/figures/static/."""
from __future__ import annotations

import argparse

from nerfpipe.cli import stage_main
from nerfpipe.config.nerf import GroupEval, group_eval
from nerfpipe.group_eval import evaluate_group


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default="data/scenes/static")
    return ap


def configure(params, args) -> GroupEval:
    return group_eval(params, "train_static", "variants", "eval_static", "data.static")


def run(cfg: GroupEval, args) -> None:
    evaluate_group("train_static", "static", cfg.names, cfg.seeds, cfg.eval, cfg.data, args.scene, dynamic=False,
                   title="Static NeRF")


if __name__ == "__main__":
    stage_main(parser, configure, run)

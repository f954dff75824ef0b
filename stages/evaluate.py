"""Stage eval_static / eval_pretrain: test-view scores of every run (member x seed) of a training group (dynamic:
whole, moving and static pixels) into metrics/<static|pretrain>/<run>.json, the table reports/tables/<...>.csv (mean
and std over seeds) and figures under reports/figures/<...>/."""
from __future__ import annotations

import argparse

from nerfpipe.config.nerf import TRAINING_GROUPS, GroupEval, group_eval
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.evaluate import evaluate_group


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(TRAINING_GROUPS))
    return ap


def configure(params, args) -> GroupEval:
    return group_eval(params, args.group)


def run(cfg: GroupEval, args) -> None:
    evaluate_group(args.group, cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

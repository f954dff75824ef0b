"""Stage eval_finetune: scores the model each fine-tuning run (model x sampler x start seed x seed) kept at every evaluation step
on the test frames (metrics/finetune/<run>.json), the table reports/tables/finetune.csv (mean and std over seeds at
every evaluation step, and each guided sampler's paired difference to uniform), and figures under
reports/figures/finetune/: curves with the spread, and one test frame and a crop around its moving part."""
from __future__ import annotations

import argparse

from nerfpipe.config.finetune import EvalFinetuneConfig, eval_steps, load_start_seeds
from nerfpipe.config.scenes import EVAL_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_list, load_section, section
from nerfpipe.nerf.pixel_samplers import SAMPLERS
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.evaluate import FinetuneEval, evaluate_finetune


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> FinetuneEval:
    runs = tuple((m, s) for s in SAMPLERS
                 for m in load_list(f"finetune.{s}.models", params, str, allow_empty=True))
    steps = eval_steps(load_list("finetune.eval_at", params, float), section(params, "pretrain.train.steps"))
    return FinetuneEval(runs, load_start_seeds(params), load_list("finetune.seeds", params), steps,
                        load_section(EvalFinetuneConfig, "eval_finetune", params),
                        load_section(SceneLoadConfig, "data.dynamic", params, keys=EVAL_LOAD_KEYS))


def run(cfg: FinetuneEval, args) -> None:
    evaluate_finetune(cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage finetune_<sampler>@<model>-<start>-<seed>: continue the pretrained <model> of seed <start> (one of
finetune.start_seeds) with the <sampler> pixel sampler (uniform, or the report's mse / delta, guided by that start's
weight maps) and this run's own <seed>, keeping the model at finetune.eval_at x pretrain.train.steps; writes
runs/finetune/<model>-<sampler>-from<start>-<seed>/ (eval_finetune scores it)."""
from __future__ import annotations

import argparse

from nerfpipe.config.finetune import FinetuneTrainConfig, MSEMapConfig, eval_steps, sampler_knobs
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_list, load_section, section
from nerfpipe.nerf.pixel_samplers import SAMPLERS
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.finetune import FinetuneRun, finetune_member


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sampler", required=True, choices=list(SAMPLERS))
    ap.add_argument("--model", required=True, help="a key of pretrain.models")
    ap.add_argument("--start-seed", type=int, required=True,
                    help="the pretrained run's seed it continues (one of finetune.start_seeds)")
    ap.add_argument("--seed", type=int, required=True, help="this run's seed (pixel draws, point jitter)")
    return ap


def configure(params, args) -> FinetuneRun:
    knobs = load_section(SAMPLERS[args.sampler].knobs, f"finetune.{args.sampler}", params,
                         keys=sampler_knobs(args.sampler))
    mse_map = None
    if hasattr(knobs, "refresh_every"):     # a sampler that can rebuild its MSE map reads the map's knobs
        mse_map = load_section(MSEMapConfig, "weightmaps.mse", params, keys=("patch", "exponent", "precision", "chunk"))
    steps = eval_steps(load_list("finetune.eval_at", params, float), section(params, "pretrain.train.steps"))
    return FinetuneRun(args.sampler, knobs, load_section(FinetuneTrainConfig, "finetune.train", params), steps,
                       load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS), mse_map,
                       args.start_seed)


def run(cfg: FinetuneRun, args) -> None:
    finetune_member(args.model, args.seed, cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

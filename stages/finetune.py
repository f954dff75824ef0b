"""Stage finetune_<sampler>@<model>-<seed>: continue the pretrained <model> of that seed with the <sampler> pixel
sampler (uniform, or the report's mse / delta), scoring the test frames at finetune.eval_at x pretrain.train.steps;
writes runs/finetune/<model>-<sampler>-<seed>/ and metrics/finetune/<model>-<sampler>-<seed>.json."""
from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nerfpipe import provenance
from nerfpipe.cli import stage_main
from nerfpipe.config import load_list, load_section, section
from nerfpipe.config.finetune import (FINETUNE_SAMPLERS, SAMPLER_KNOBS, SAMPLER_RUNS, FinetuneEvalConfig,
                                      FinetuneTrainConfig, MSEMapConfig, eval_steps)
from nerfpipe.config.scenes import EVAL_LOAD_KEYS, SceneLoadConfig
from nerfpipe.data.from_config import load_split
from nerfpipe.finetune import finetune_run, run_metrics
from nerfpipe.runs import RunLayout
from nerfpipe.runtime import pick_device
from nerfpipe.utils import read_json, write_json


@dataclass(frozen=True)
class FinetuneRun:
    sampler: str
    knobs: object                  # the sampler's knobs (MSERunsConfig / DeltaRunsConfig / UniformRunsConfig)
    train: FinetuneTrainConfig
    eval: FinetuneEvalConfig
    steps: tuple[int, ...]         # absolute steps of the evaluations
    data: SceneLoadConfig
    mse_map: MSEMapConfig | None   # mse: the map's knobs, for refreshes


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sampler", required=True, choices=FINETUNE_SAMPLERS)
    ap.add_argument("--model", required=True, help="a key of pretrain.models")
    ap.add_argument("--seed", type=int, required=True, help="the seed of the pretrained run and of this run")
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> FinetuneRun:
    eval_at = load_list("finetune.eval_at", params, float)
    pretrain_steps = section(params, "pretrain.train.steps")
    knobs = load_section(SAMPLER_RUNS[args.sampler], f"finetune.{args.sampler}", params,
                         keys=SAMPLER_KNOBS[args.sampler])
    mse_map = None
    if args.sampler == "mse":
        mse_map = load_section(MSEMapConfig, "weightmaps.mse", params, keys=("patch", "exponent", "precision", "chunk"))
    return FinetuneRun(args.sampler, knobs, load_section(FinetuneTrainConfig, "finetune.train", params),
                       load_section(FinetuneEvalConfig, "finetune.eval", params),
                       eval_steps(eval_at, pretrain_steps), mse_map=mse_map,
                       data=load_section(SceneLoadConfig, "data.dynamic", params, keys=EVAL_LOAD_KEYS))


def run(cfg: FinetuneRun, args) -> None:
    layout = RunLayout("finetune", f"{args.model}-{cfg.sampler}-{args.seed}")
    device = pick_device()
    train = load_split(cfg.data, args.scene, "train", dynamic=True)
    val = load_split(cfg.data, args.scene, "val", dynamic=True, max_frames=1)
    test = load_split(cfg.data, args.scene, "test", dynamic=True)
    guide, map_seconds = {}, 0.0
    if cfg.sampler in ("mse", "delta"):
        maps = Path("runs/weightmaps") / f"{cfg.sampler}-{args.seed}"
        map_seconds = read_json(maps / "info.json")["map_seconds"]
        guide = {"weights": np.load(maps / "weights.npy")} if cfg.sampler == "mse" else {
            "mask": np.load(maps / "mask.npy"), "mix": cfg.knobs.mix}
        guide["uniform_fraction"] = cfg.knobs.uniform_fraction
    summary, results = finetune_run(
        RunLayout.of("pretrain", args.model, args.seed).out, cfg.sampler, cfg.train, cfg.eval, cfg.steps, train, val,
        test, layout.out, seed=args.seed, device=device, log_dir=layout.logs, resume_dir=layout.resume,
        code_version=provenance.running_code_digest(), mse_map=cfg.mse_map,
        refresh_every=getattr(cfg.knobs, "refresh_every", 0), **guide)
    metrics = run_metrics(args.model, cfg.sampler, args.seed, summary, results, map_seconds)
    write_json(metrics, Path("metrics/finetune") / f"{layout.run}.json")
    layout.drop_resume()
    print(f"finetune {layout.run}: " + json.dumps({s: round(r["psnr"], 3) for s, r in results.items()}))


if __name__ == "__main__":
    stage_main(parser, configure, run)

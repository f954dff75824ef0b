"""Stage eval_finetune: the fine-tuning runs (model x sampler x seed) as reports/tables/finetune.csv (mean and std
over seeds at every evaluation step, and each guided sampler's paired difference to uniform), the perceptual
metrics of every evaluation step's saved renders (metrics/finetune_perceptual/), and figures under
reports/figures/finetune/: curves with the spread, and one test frame and a crop around its moving part."""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nerfpipe import finetune_figures
from nerfpipe.cli import stage_main
from nerfpipe.config import load_list, load_section, section
from nerfpipe.config.finetune import FINETUNE_SAMPLERS, EvalFinetuneConfig, eval_steps
from nerfpipe.config.scenes import EVAL_LOAD_KEYS, SceneLoadConfig
from nerfpipe.data.from_config import load_split
from nerfpipe.evaluate import view_metrics
from nerfpipe.finetune_table import finetune_table, run_rows
from nerfpipe.metrics import moving_crop
from nerfpipe.utils import read_json, write_json


@dataclass(frozen=True)
class EvalFinetune:
    runs: tuple[tuple[str, str], ...]       # (model, sampler)
    seeds: tuple[int, ...]
    steps: tuple[int, ...]
    figures: EvalFinetuneConfig
    data: SceneLoadConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scene", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> EvalFinetune:
    runs = tuple((m, s) for s in FINETUNE_SAMPLERS
                 for m in load_list(f"finetune.{s}.models", params, str, allow_empty=True))
    steps = eval_steps(load_list("finetune.eval_at", params, float), section(params, "pretrain.train.steps"))
    return EvalFinetune(runs, load_list("finetune.seeds", params), steps,
                        load_section(EvalFinetuneConfig, "eval_finetune", params),
                        load_section(SceneLoadConfig, "data.dynamic", params, keys=EVAL_LOAD_KEYS))


def perceptual_scores(views: np.lib.npyio.NpzFile, test, names: tuple[str, ...], crop: int) -> dict[str, dict]:
    """``{step: {metric: mean over test frames}}`` of a run's saved 8-bit renders."""
    out = {}
    for key in views.files:
        renders = views[key].astype(np.float32) / 255.0
        n = len(renders)
        scores = view_metrics(renders, test.images[:n], None if test.masks is None else test.masks[:n], names, crop)
        out[key.split("_")[1]] = {k: v for k, v in scores.items() if any(k.startswith(p) for p in names)}
    return out


def run(cfg: EvalFinetune, args) -> None:
    test = load_split(cfg.data, args.scene, "test", dynamic=True)
    metrics = {}
    for m, s in cfg.runs:
        for seed in cfg.seeds:
            run_name = f"{m}-{s}-{seed}"
            metrics[(m, s, seed)] = read_json(Path("metrics/finetune") / f"{run_name}.json")
            steps = (perceptual_scores(np.load(Path("runs/finetune") / run_name / "views.npz"), test,
                                       cfg.figures.perceptual, cfg.figures.crop) if cfg.figures.perceptual else {})
            # one file per configured run, even without perceptual metrics: the report reads the fine-tuning runs
            # from this folder (an output of this stage only), never files that removed members left behind
            write_json({"model": m, "sampler": s, "seed": seed, **(steps[max(steps, key=int)] if steps else {}),
                        "steps": steps}, Path("metrics/finetune_perceptual") / f"{run_name}.json")
            for step, scores in steps.items():
                metrics[(m, s, seed)]["steps"][step].update(scores)
    rows = run_rows(metrics)
    table = finetune_table(rows)
    Path("reports/tables").mkdir(parents=True, exist_ok=True)
    table.to_csv("reports/tables/finetune.csv", index=False, float_format="%.4f")
    fig_dir = Path("reports/figures/finetune")
    finetune_figures.plot_curves(rows, fig_dir / "curves.png")
    frame = min(cfg.figures.frame, len(test) - 1)
    mask = None if test.masks is None else test.masks[frame]
    box = moving_crop(mask, test.H, test.W, cfg.figures.crop)
    seed = cfg.seeds[0]
    for model in dict.fromkeys(m for m, _ in cfg.runs):
        renders, scores = {}, {}
        for m, s in cfg.runs:
            if m != model:
                continue
            views = np.load(Path("runs/finetune") / f"{m}-{s}-{seed}" / "views.npz")
            renders[s] = {int(k.split("_")[1]): views[k][frame] for k in views.files}
            for step, img in renders[s].items():
                err = np.mean((img.astype(np.float64) / 255 - test.images[frame]) ** 2)
                scores[(s, step)] = float(-10 * np.log10(err))
        t = f" (t = {float(test.times[frame]):.3f})" if test.times is not None else ""
        finetune_figures.plot_frames(renders, test.images[frame], fig_dir / f"{model}_frames.png",
                                     f"{model}: test frame {frame}{t}, seed {seed}, by pixel sampler and step",
                                     scores=scores)
        finetune_figures.plot_frames(renders, test.images[frame], fig_dir / f"{model}_crops.png",
                                     f"{model}: crop around the moving part of test frame {frame}", box=box,
                                     scores=scores)
    print(table.to_string(index=False))


if __name__ == "__main__":
    stage_main(parser, configure, run)

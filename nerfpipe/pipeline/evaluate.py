"""The evaluation stages as the pipeline runs them: every run (member x seed) of a training group into metrics, a
table and figures (``eval_static``, ``eval_pretrain``), and the fine-tuning comparison (``eval_finetune``). Loads
trained models and saved renders; needs no training code."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nerfpipe.config.finetune import EvalFinetuneConfig
from nerfpipe.config.nerf import TRAINING_GROUPS, GroupEval
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import read_json, write_json
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import VIEWS_FILE, load_model
from nerfpipe.evaluation.scoring import evaluate_run, view_metrics
from nerfpipe.evaluation.tables import finetune_table, run_rows, seed_table
from nerfpipe.image import metrics
from nerfpipe.nerf.cameras import circle_poses
from nerfpipe.nerf.model import render_poses
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.paths import RunLayout, finetune_name
from nerfpipe.reporting import figures
from nerfpipe.reporting import finetune as finetune_figures

# Columns of the static / pretrain tables: mean (and _std over seeds) of the scores, mean of the costs.
SCORE_KEYS = ("psnr", "ssim", "psnr_min_view", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static")
COST_KEYS = ("train_seconds", "ms_per_step", "samples_per_ray", "render_seconds_per_view", "train_peak_rss_mb",
             "eval_peak_rss_mb",
             "grid_fallbacks", "final_val_opacity")
FIRST_KEYS = ("field", "point_sampler", "params", "steps")


TITLES = {"static": "Static NeRF", "dynamic": "Dynamic NeRF (pretrain)"}


def evaluate_group(group: str, cfg: GroupEval) -> dict:
    """Every run ``<name>-<seed>`` of a training group: ``metrics/<group>/<run>.json``, the table
    ``reports/tables/<group>.csv`` (mean and std over seeds) and figures in ``reports/figures/<group>/`` (the
    metrics group's name: ``static`` or ``pretrain``)."""
    g = TRAINING_GROUPS[group]
    names, seeds, ev, title = cfg.names, cfg.seeds, cfg.eval, TITLES[group]
    test = load_split(cfg.data, paths.scene_dir(group), "test", dynamic=group == "dynamic",
                      max_frames=ev.max_views or None)
    device = pick_device()
    results, first_views, worst = {}, {}, {}
    for name in names:
        for seed in seeds:
            layout = RunLayout.of(g.stage, name, seed)
            res, views = evaluate_run(layout.out, test, device, precision=ev.precision, chunk=ev.chunk,
                                      perceptual=ev.perceptual, crop=ev.crop)
            results[(name, seed)] = res
            write_json({"name": name, **res}, paths.metrics_file(g.metrics, layout.run))
            if seed == seeds[0]:
                first_views[name] = views["rgb"][0]
            if name not in worst or res["psnr_min_view"] < worst[name][0]:
                k = res["worst_view"]
                worst[name] = (res["psnr_min_view"], f"seed {seed}, view {k}", views["rgb"][k], test.images[k])
            extra = "".join(f", {k} {res[k]:.2f}" for k in ("psnr_moving", "psnr_static") if k in res)
            print(f"{g.metrics}/{layout.run}: PSNR {res['psnr']:.3f} dB, SSIM {res['ssim']:.4f}{extra}")
    perceptual = tuple(f"{m}{part}" for m in metrics.perceptual_names() for part in ("", "_moving"))
    table = seed_table(results, (*SCORE_KEYS, *perceptual), COST_KEYS, FIRST_KEYS)
    table = table.dropna(axis=1, how="all")
    out = paths.table_file(g.metrics)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.4f")

    fig_dir = paths.figure_dir(g.metrics)
    figures.plot_curves({n: [RunLayout.of(g.stage, n, s).logs for s in seeds] for n in names},
                        fig_dir / "curves.png", f"{title}: training curves (mean and range over seeds {list(seeds)})")
    scores = {n: metrics.psnr(first_views[n], test.images[0]) for n in names}
    frame = "" if test.times is None else f" (t = {float(test.times[0]):.3f})"
    figures.plot_views(test.images[0], first_views, scores, fig_dir / "views.png",
                       f"{title}: test view 0{frame}, seed {seeds[0]}",
                       mask=None if test.masks is None else test.masks[0])
    figures.plot_speed_accuracy(table, fig_dir / "speed_accuracy.png", f"{title}: train seconds vs test PSNR")
    figures.plot_failures(worst, fig_dir / "failures.png", f"{title}: the worst test view of each method (over seeds)")
    if ev.gif_frames:
        h = w = ev.gif_resolution
        focal = test.focal * ev.gif_resolution / test.W
        common = dict(height=h, width=w, focal=focal, near=test.near, far=test.far,
                      white_background=test.white_background, precision=ev.precision, chunk=ev.chunk, device=device)
        if test.times is None:  # static: a turntable of the best method's first seed
            best = table.loc[table["psnr"].idxmax(), "name"]
            model, _ = load_model(RunLayout.of(g.stage, best, seeds[0]).out, device)
            radius = float(np.linalg.norm(test.poses[0][:3, 3]))
            elevation = float(np.degrees(np.arcsin(np.clip(test.poses[0][2, 3] / radius, -1, 1))))
            poses = circle_poses(ev.gif_frames, radius=radius, elevation_deg=max(elevation, 20.0))
            figures.save_gif(render_poses(model, poses, **common), fig_dir / "turntable.gif")
        else:  # dynamic: each method from the first test camera, sweeping time 0 -> 1
            times = list(np.linspace(0.0, 1.0, ev.gif_frames))
            for name in names:
                model, _ = load_model(RunLayout.of(g.stage, name, seeds[0]).out, device)
                figures.save_gif(render_poses(model, [test.poses[0]] * ev.gif_frames, times=times, **common),
                                 fig_dir / f"{name}_time.gif")
    return results


@dataclass(frozen=True)
class FinetuneEval:
    """What ``eval_finetune`` reads: the fine-tuning runs (model, sampler), seeds and evaluation steps, its own knobs
    (perceptual metrics, the figures' frame and crop) and the evaluation part of the dynamic data section."""
    runs: tuple[tuple[str, str], ...]
    seeds: tuple[int, ...]
    steps: tuple[int, ...]
    figures: EvalFinetuneConfig
    data: SceneLoadConfig


def perceptual_scores(views, test, names: tuple[str, ...], crop: int) -> dict[str, dict]:
    """``{step: {metric: mean over test frames}}`` of a run's saved 8-bit renders (an ``.npz`` of ``step_<k>``)."""
    out = {}
    for key in views.files:
        renders = views[key].astype(np.float32) / 255.0
        n = len(renders)
        scores = view_metrics(renders, test.images[:n], None if test.masks is None else test.masks[:n], names, crop)
        out[key.split("_")[1]] = {k: v for k, v in scores.items() if any(k.startswith(p) for p in names)}
    return out


def evaluate_finetune(cfg: FinetuneEval) -> None:
    """The fine-tuning runs as ``reports/tables/finetune.csv`` (mean and std over seeds at every evaluation step,
    and each guided sampler's paired difference to uniform), the perceptual metrics of every evaluation step's saved
    renders (``metrics/finetune_perceptual/``), and figures under ``reports/figures/finetune/``."""
    test = load_split(cfg.data, paths.scene_dir("dynamic"), "test", dynamic=True)
    runs_dir = paths.RUNS / "finetune"
    records = {}
    for m, s in cfg.runs:
        for seed in cfg.seeds:
            run_name = finetune_name(m, s, seed)
            records[(m, s, seed)] = read_json(paths.metrics_file("finetune", run_name))
            steps = (perceptual_scores(np.load(runs_dir / run_name / VIEWS_FILE), test, cfg.figures.perceptual,
                                       cfg.figures.crop) if cfg.figures.perceptual else {})
            # one file per configured run, even without perceptual metrics: the report reads the fine-tuning runs
            # from this folder (an output of this stage only), never files that removed members left behind
            write_json({"model": m, "sampler": s, "seed": seed, **(steps[max(steps, key=int)] if steps else {}),
                        "steps": steps}, paths.metrics_file("finetune_perceptual", run_name))
            for step, scores in steps.items():
                records[(m, s, seed)]["steps"][step].update(scores)
    rows = run_rows(records)
    table = finetune_table(rows)
    out = paths.table_file("finetune")
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.4f")
    fig_dir = paths.figure_dir("finetune")
    finetune_figures.plot_curves(rows, fig_dir / "curves.png")
    frame = min(cfg.figures.frame, len(test) - 1)
    mask = None if test.masks is None else test.masks[frame]
    box = metrics.moving_crop(mask, test.H, test.W, cfg.figures.crop)
    seed = cfg.seeds[0]
    for model in dict.fromkeys(m for m, _ in cfg.runs):
        renders, scores = {}, {}
        for m, s in cfg.runs:
            if m != model:
                continue
            views = np.load(runs_dir / finetune_name(m, s, seed) / VIEWS_FILE)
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

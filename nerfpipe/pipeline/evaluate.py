"""The evaluation stages as the pipeline runs them: every run (member x seed) of a training group into metrics, a
table and figures (``eval_static``, ``eval_pretrain``), and the fine-tuning comparison (``eval_finetune``). Loads
trained models and saved renders; needs no training code."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from nerfpipe.config.finetune import EvalFinetuneConfig
from nerfpipe.config.nerf import TRAINING_GROUPS, GroupEval
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import read_json, write_json
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import FINETUNE_FILE, SUMMARY_FILE, load_model, snapshot_file
from nerfpipe.evaluation.scoring import evaluate_run, score_model
from nerfpipe.evaluation.tables import finetune_table, run_rows, seed_table
from nerfpipe.image import metrics
from nerfpipe.image.io import to_uint8
from nerfpipe.nerf.cameras import circle_poses
from nerfpipe.nerf.model import render_poses
from nerfpipe.nerf.pixel_samplers import SAMPLERS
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
                      spread_frames=ev.max_views or None)
    device = pick_device()
    results, first_views, worst = {}, {}, {}
    for name in names:
        for seed in seeds:
            layout = RunLayout.of(g.stage, name, seed)
            res, views = evaluate_run(layout.out, test, device, precision=ev.precision, chunk=ev.chunk,
                                      perceptual=ev.perceptual, crop=ev.crop)
            results[(name, seed)] = res
            write_json({"name": name, **res}, paths.metrics_file(g.metrics, layout.run))
            # copies of the views the figures show: a slice would keep the run's whole stack of renders alive
            # (50 views at 400 px: 96 MB a run, over 700 MB by the eighth)
            if seed == seeds[0]:
                first_views[name] = views["rgb"][0].copy()
            if name not in worst or res["psnr_min_view"] < worst[name][0]:
                k = res["worst_view"]
                worst[name] = (res["psnr_min_view"], f"seed {seed}, view {k}", views["rgb"][k].copy(), test.images[k])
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
    """What ``eval_finetune`` reads: the fine-tuning runs (model, sampler), the pretrained seeds they start from, their
    own seeds and evaluation steps, its own knobs (precision, test frames, perceptual metrics, the figures' frame and
    crop) and the evaluation part of the dynamic data section."""
    runs: tuple[tuple[str, str], ...]
    start_seeds: tuple[int, ...]
    seeds: tuple[int, ...]
    steps: tuple[int, ...]
    eval: EvalFinetuneConfig
    data: SceneLoadConfig


# per-view bookkeeping of score_model that the fine-tuning table does not average, and the render clock (a timing
# of this stage: it would show every run as changed in `dvc metrics diff` whenever one run reruns)
NOT_TABULATED = ("psnr_min_view", "worst_view", "views", "render_seconds_per_view")


def score_finetune_run(run_dir, steps: tuple[int, ...], test, device, ev: EvalFinetuneConfig
                       ) -> tuple[dict, dict[int, np.ndarray]]:
    """A fine-tuning run's metrics file (the last evaluation step's scores at the top level, so `dvc metrics show`
    reads as a table, and every step under ``steps``) from the models it kept at ``steps``, and the renders of
    frame ``ev.frame`` at each step."""
    run = read_json(run_dir / FINETUNE_FILE)
    weight_map = SAMPLERS[run["sampler"]].weight_map
    run["map_seconds"] = (0.0 if weight_map is None else     # the map's cost is the guided sampler's
                          read_json(paths.weightmap_dir(weight_map, run["start_seed"]) / "info.json")["map_seconds"])
    kept = [int(k) for k in run["steps"]]
    if kept != list(steps):
        raise ValueError(f"{run_dir}: the run kept its model at steps {kept}, finetune.eval_at asks for {list(steps)}; "
                         f"rerun its fine-tuning stage (dvc repro)")
    scores, frames = {}, {}
    for step in steps:
        model, info = load_model(snapshot_file(run_dir, step), device)
        res, views = score_model(model, test, device, precision=ev.precision, chunk=ev.chunk,
                                 perceptual=ev.perceptual, crop=ev.crop)
        scores[str(step)] = {**{k: v for k, v in res.items() if k not in NOT_TABULATED}, **run["steps"][str(step)]}
        frames[step] = views["rgb"][min(ev.frame, len(views["rgb"]) - 1)].copy()    # not the whole stack
    last = scores[str(steps[-1])]
    record = {k: v for k, v in run.items() if k != "steps"}
    record.update({k: v for k, v in last.items() if k not in record}, views=res["views"], steps=scores)
    return record, frames


def region_masks(n: int, height: int, width: int, region: tuple[float, float], side: int) -> np.ndarray:
    """(n, height, width) masks, each the ``side`` square centred at ``region`` (row, column as fractions of the
    frame), kept inside the frame: the moving part of real frames, which carry no motion masks."""
    side = min(side, height, width)
    top = int(np.clip(round(region[0] * height - side / 2), 0, height - side))
    left = int(np.clip(round(region[1] * width - side / 2), 0, width - side))
    mask = np.zeros((height, width), dtype=bool)
    mask[top:top + side, left:left + side] = True
    return np.repeat(mask[None], n, axis=0)


def start_scores(cfg: FinetuneEval, test, device) -> pd.DataFrame:
    """The pretrained models the fine-tuning runs continue, scored on the same test frames: the curves' shared
    start (one row per model and start seed, at its pretraining step)."""
    rows = []
    for model_name in dict.fromkeys(m for m, _ in cfg.runs):
        for start in cfg.start_seeds:
            run_dir = RunLayout.of("pretrain", model_name, start).out
            model, _ = load_model(run_dir, device)
            res, _ = score_model(model, test, device, precision=cfg.eval.precision, chunk=cfg.eval.chunk,
                                 perceptual=cfg.eval.perceptual, crop=cfg.eval.crop)
            rows.append({"model": model_name, "start_seed": start,
                         "step": int(read_json(run_dir / SUMMARY_FILE)["steps"]),
                         **{k: v for k, v in res.items() if isinstance(v, (int, float))}})
    return pd.DataFrame(rows)


def evaluate_finetune(cfg: FinetuneEval) -> None:
    """Every fine-tuning run's kept models scored on the test frames (``metrics/finetune/<run>.json``), the table
    ``reports/tables/finetune.csv`` (mean and std over seeds at every evaluation step, and each guided sampler's
    paired difference to uniform) and figures under ``reports/figures/finetune/``."""
    test = load_split(cfg.data, paths.scene_dir("dynamic"), "test", dynamic=True,
                      spread_frames=cfg.eval.max_views or None)
    moving_part = "motion masks" if test.masks is not None else "none"
    if test.masks is None and cfg.eval.region:
        test = replace(test, masks=region_masks(len(test), test.H, test.W, cfg.eval.region, cfg.eval.crop))
        moving_part = (f"a {min(cfg.eval.crop, test.H, test.W)} px square centred at {list(cfg.eval.region)} of the "
                       "frame (eval_finetune.region)")
    device = pick_device()
    records, frames = {}, {}
    for m, s in cfg.runs:
        for start in cfg.start_seeds:
            for seed in cfg.seeds:
                run_name = finetune_name(m, s, start, seed)
                key = (m, s, start, seed)
                record, frames[key] = score_finetune_run(paths.RUNS / "finetune" / run_name, cfg.steps, test, device,
                                                         cfg.eval)
                record["moving_part"] = moving_part        # what the *_moving metrics score
                write_json(record, paths.metrics_file("finetune", run_name))
                records[key] = record
                print(f"finetune/{run_name}: PSNR by step " + ", ".join(f"{k} {v['psnr']:.3f}"
                                                                       for k, v in record["steps"].items()))
    rows = run_rows(records)
    table = finetune_table(rows)
    out = paths.table_file("finetune")
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.4f")
    fig_dir = paths.figure_dir("finetune")
    finetune_figures.plot_curves(rows, fig_dir / "curves.png", start=start_scores(cfg, test, device))
    frame = min(cfg.eval.frame, len(test) - 1)
    mask = None if test.masks is None else test.masks[frame]
    box = metrics.moving_crop(mask, test.H, test.W, cfg.eval.crop)
    start, seed = cfg.start_seeds[0], cfg.seeds[0]
    for model in dict.fromkeys(m for m, _ in cfg.runs):
        renders = {s: frames[(m, s, start, seed)] for m, s in cfg.runs if m == model}
        scores = {(s, step): metrics.psnr(img, test.images[frame]) for s, by_step in renders.items()
                  for step, img in by_step.items()}
        renders = {s: {step: to_uint8(img) for step, img in by_step.items()} for s, by_step in renders.items()}
        t = f" (t = {float(test.times[frame]):.3f})" if test.times is not None else ""
        finetune_figures.plot_frames(renders, test.images[frame], fig_dir / f"{model}_frames.png",
                                     f"{model}: test frame {frame}{t}, from pretrained seed {start}, seed {seed}, "
                                     "by pixel sampler and step",
                                     scores=scores)
        top, left, bottom, right = box
        crop_scores = {(s, step): metrics.psnr(frames[(model, s, start, seed)][step][top:bottom, left:right],
                                               test.images[frame][top:bottom, left:right]) for s, step in scores}
        finetune_figures.plot_frames(renders, test.images[frame], fig_dir / f"{model}_crops.png",
                                     f"{model}: crop around the moving part of test frame {frame} (PSNR on the crop)",
                                     box=box, scores=crop_scores)
    print(table.to_string(index=False))

"""Evaluate every run (member x seed) of a NeRF training stage into metrics, a table and figures: what
``eval_static`` and ``eval_pretrain`` share. Loads trained models; needs no training code."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import figures, metrics
from .cameras import circle_poses
from .config.nerf import EvalConfig
from .config.scenes import SceneLoadConfig
from .data.from_config import load_split
from .evaluate import evaluate_run
from .model import load_model, render_poses
from .runs import RunLayout
from .runtime import pick_device
from .tables import seed_table
from .utils import write_json

# Columns of the static / pretrain tables: mean (and _std over seeds) of the scores, mean of the costs.
SCORE_KEYS = ("psnr", "ssim", "psnr_min_view", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static",
              *(f"{m}{part}" for m in metrics.PERCEPTUAL for part in ("", "_moving")))
COST_KEYS = ("train_seconds", "ms_per_step", "samples_per_ray", "render_seconds_per_view", "train_peak_rss_mb",
             "eval_peak_rss_mb",
             "grid_fallbacks", "final_val_opacity")
FIRST_KEYS = ("field", "point_sampler", "params", "steps")


def evaluate_group(train_stage: str, group: str, names: tuple[str, ...], seeds: tuple[int, ...], ev: EvalConfig,
                   load_cfg: SceneLoadConfig, scene: str | Path, *, dynamic: bool, title: str) -> dict:
    """Every run ``<name>-<seed>`` of ``train_stage``: ``metrics/<group>/<run>.json``, the table
    ``reports/tables/<group>.csv`` (mean and std over seeds) and figures in ``reports/figures/<group>/``."""
    test = load_split(load_cfg, scene, "test", dynamic=dynamic, max_frames=ev.max_views or None)
    device = pick_device()
    results, first_views, worst = {}, {}, {}
    for name in names:
        for seed in seeds:
            layout = RunLayout.of(train_stage, name, seed)
            res, views = evaluate_run(layout.out, test, device, precision=ev.precision, chunk=ev.chunk,
                                      perceptual=ev.perceptual, crop=ev.crop)
            results[(name, seed)] = res
            write_json({"name": name, **res}, Path("metrics") / group / f"{layout.run}.json")
            if seed == seeds[0]:
                first_views[name] = views["rgb"][0]
            if name not in worst or res["psnr_min_view"] < worst[name][0]:
                k = res["worst_view"]
                worst[name] = (res["psnr_min_view"], f"seed {seed}, view {k}", views["rgb"][k], test.images[k])
            extra = "".join(f", {k} {res[k]:.2f}" for k in ("psnr_moving", "psnr_static") if k in res)
            print(f"{group}/{layout.run}: PSNR {res['psnr']:.3f} dB, SSIM {res['ssim']:.4f}{extra}")
    table = seed_table(results, SCORE_KEYS, COST_KEYS, FIRST_KEYS)
    table = table.dropna(axis=1, how="all")
    Path("reports/tables").mkdir(parents=True, exist_ok=True)
    table.to_csv(Path("reports/tables") / f"{group}.csv", index=False, float_format="%.4f")

    fig_dir = Path("reports/figures") / group
    figures.plot_curves({n: [RunLayout.of(train_stage, n, s).logs for s in seeds] for n in names},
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
            model, _ = load_model(RunLayout.of(train_stage, best, seeds[0]).out, device)
            radius = float(np.linalg.norm(test.poses[0][:3, 3]))
            elevation = float(np.degrees(np.arcsin(np.clip(test.poses[0][2, 3] / radius, -1, 1))))
            poses = circle_poses(ev.gif_frames, radius=radius, elevation_deg=max(elevation, 20.0))
            figures.save_gif(render_poses(model, poses, **common), fig_dir / "turntable.gif")
        else:  # dynamic: each method from the first test camera, sweeping time 0 -> 1
            times = list(np.linspace(0.0, 1.0, ev.gif_frames))
            for name in names:
                model, _ = load_model(RunLayout.of(train_stage, name, seeds[0]).out, device)
                figures.save_gif(render_poses(model, [test.poses[0]] * ev.gif_frames, times=times, **common),
                                 fig_dir / f"{name}_time.gif")
    return results

"""What the training and evaluation stages share: load the scene as params describe it, train one named model,
evaluate a group of models into metrics, a table and figures."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from . import evaluate
from .config import (ConfigError, DynamicSceneConfig, EvalConfig, FieldConfig, NeRFTrainConfig, StaticSceneConfig)
from .data.from_config import load_split
from .train import TrainSummary, train_nerf
from .utils import pick_device, write_json

METRIC_COLUMNS = ["field", "sampler", "psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving", "ssim_static",
                  "psnr_min_view", "params", "train_seconds", "ms_per_step", "samples_per_ray", "steps", "render_seconds_per_view",
                  "views"]


def pick_member(members: dict[str, FieldConfig], name: str, key_path: str) -> FieldConfig:
    if name not in members:
        raise ConfigError(f"{key_path}.{name}: no such entry; defined: {', '.join(members)}")
    return members[name]


def train_member(name: str, field: FieldConfig, train: NeRFTrainConfig,
                 data_cfg: StaticSceneConfig | DynamicSceneConfig, scene: str | Path, out: str | Path,
                 logs: str | Path) -> TrainSummary:
    train_data = load_split(data_cfg, scene, "train")
    val = load_split(data_cfg, scene, "val", max_frames=train.eval_views)
    return train_nerf(field, train, train_data, val, Path(out) / name, log_dir=Path(logs) / name,
                      device=pick_device())


def evaluate_group(stage: str, members: dict[str, FieldConfig], precision: str, ev: EvalConfig,
                   data_cfg: StaticSceneConfig | DynamicSceneConfig, scene: str | Path, runs: str | Path,
                   logs: str | Path, *, title: str) -> dict[str, dict]:
    """Metrics ``metrics/<stage>/<name>.json``, ``reports/tables/<stage>.csv`` and figures ``reports/figures/<stage>_*``."""
    test = load_split(data_cfg, scene, "test", max_frames=ev.max_views or None)
    device = pick_device()
    results, first_views = {}, {}
    for name, field in members.items():
        res, views = evaluate.evaluate_run(Path(runs) / name, test, device, precision=precision, chunk=ev.chunk)
        results[name] = {"field": field.field, **res}
        first_views[name] = views["rgb"][0]
        write_json(results[name], f"metrics/{stage}/{name}.json")
        extra = "".join(f", {k} {res[k]:.2f}" for k in ("psnr_moving", "psnr_static") if k in res)
        print(f"{stage}@{name}: PSNR {res['psnr']:.3f} dB, SSIM {res['ssim']:.4f}{extra}")
    columns = [c for c in METRIC_COLUMNS if any(c in r for r in results.values())]
    evaluate.write_metrics_table(results, f"reports/tables/{stage}.csv", columns)
    evaluate.plot_curves({n: Path(logs) / n for n in members}, f"reports/figures/{stage}_curves.png",
                         f"{title}: training curves")
    scores = {n: evaluate.metrics.psnr(first_views[n], test.images[0]) for n in members}
    mask = None if test.masks is None else test.masks[0]
    frame = "" if test.times is None else f" (t = {float(test.times[0]):.3f})"
    evaluate.plot_views(test.images[0], first_views, scores, f"reports/figures/{stage}_views.png",
                        f"{title}: test view 0{frame}", mask=mask)
    evaluate.plot_speed_accuracy(results, f"reports/figures/{stage}_speed_accuracy.png",
                                 f"{title}: train seconds vs test PSNR")
    if ev.gif_frames:
        if test.times is None:  # static: a turntable of the best model
            best = max(results, key=lambda n: results[n]["psnr"])
            evaluate.render_gif(Path(runs) / best, test, f"reports/figures/{stage}_turntable.gif", device=device,
                                precision=precision, chunk=ev.chunk, frames=ev.gif_frames,
                                resolution=ev.gif_resolution)
        else:  # dynamic: each model from the first test camera, sweeping time 0 -> 1
            times = list(np.linspace(0.0, 1.0, ev.gif_frames))
            for name in members:
                evaluate.render_gif(Path(runs) / name, test, f"reports/figures/{stage}_{name}_time.gif",
                                    device=device, precision=precision, chunk=ev.chunk, frames=ev.gif_frames,
                                    resolution=ev.gif_resolution, times=times, fixed_pose=test.poses[0])
    return results

"""Stage eval_static: test-view PSNR/SSIM of every static variant, metrics/static/<variant>.json,
reports/tables/static.csv, training curves, a ground-truth-vs-variants grid and a turntable GIF of the best."""
from __future__ import annotations

import argparse

from nerfpipe import evaluate
from nerfpipe.config import EvalConfig, StaticSceneConfig, TrainStaticConfig, load_params, load_section
from nerfpipe.data.from_config import load_split
from nerfpipe.utils import pick_device, write_json

COLUMNS = ["field", "psnr", "ssim", "psnr_min_view", "params", "train_seconds", "ms_per_step", "steps",
           "render_seconds_per_view", "views"]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--scene", default="data/scenes/static")
    ap.add_argument("--runs", default="runs/static")
    ap.add_argument("--logs", default="logs/train_static")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    variants = load_section(TrainStaticConfig, "train_static", params).variants
    precision = load_section(TrainStaticConfig, "train_static", params).train.precision
    ev = load_section(EvalConfig, "eval_static", params)
    data_cfg = load_section(StaticSceneConfig, "data.static", params)
    test = load_split(data_cfg, args.scene, "test", max_frames=ev.max_views or None)
    device = pick_device()

    results, views = {}, {}
    for name, vcfg in variants.items():
        res, rendered = evaluate.evaluate_run(f"{args.runs}/{name}", test, device, precision=precision, chunk=ev.chunk)
        results[name] = {"field": vcfg.field, **res}
        views[name] = rendered["rgb"][0]
        write_json(results[name], f"metrics/static/{name}.json")
        print(f"eval_static@{name}: PSNR {res['psnr']:.3f} dB, SSIM {res['ssim']:.4f}")
    evaluate.write_metrics_table(results, "reports/tables/static.csv", COLUMNS)
    evaluate.plot_curves({n: f"{args.logs}/{n}" for n in variants}, "reports/figures/static_curves.png",
                         "Static NeRF variants: training curves")
    first_view_scores = {n: evaluate.metrics.psnr(views[n], test.images[0]) for n in variants}
    evaluate.plot_views(test.images[0], views, first_view_scores, "reports/figures/static_views.png",
                        "Static NeRF: test view 0")
    evaluate.plot_speed_accuracy(results, "reports/figures/static_speed_accuracy.png",
                                 "Static NeRF: train seconds vs test PSNR")
    best = max(results, key=lambda n: results[n]["psnr"])
    if ev.gif_frames:
        evaluate.render_gif(f"{args.runs}/{best}", test, "reports/figures/static_turntable.gif", device=device,
                            precision=precision, chunk=ev.chunk, frames=ev.gif_frames, resolution=ev.gif_resolution)


if __name__ == "__main__":
    main()

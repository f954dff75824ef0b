"""Stage ablate2d@<config>-<seed>: fit data/image/image.png with one named config of ablate2d.configs (a row of
report Table 1) and one seed."""
from __future__ import annotations

import argparse
from dataclasses import dataclass

from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.measure import peak_rss_mb
from nerfpipe.core.params import load_section
from nerfpipe.core.runtime import pick_device
from nerfpipe.fit2d.fit import fit_image
from nerfpipe.image.io import read_rgb_png, save_png
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.paths import RunLayout


@dataclass(frozen=True)
class Ablate2DRun:
    model: Fit2DModelConfig
    train: Fit2DTrainConfig


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", required=True, help="a key of ablate2d.configs")
    ap.add_argument("--seed", type=int, required=True)
    return ap


def configure(params, args) -> Ablate2DRun:
    return Ablate2DRun(load_section(Fit2DModelConfig, f"ablate2d.configs.{args.config}", params),
                       load_section(Fit2DTrainConfig, "ablate2d.train", params))


def run(cfg: Ablate2DRun, args) -> None:
    layout = RunLayout.of("ablate2d", args.config, args.seed)
    image = read_rgb_png(paths.IMAGE)
    result = fit_image(image, cfg.model, cfg.train, seed=args.seed, device=pick_device(),
                       log_dir=layout.logs, resume_dir=layout.resume)
    out = layout.out
    out.mkdir(parents=True, exist_ok=True)
    save_png(out / "recon.png", result.recon)
    write_json({"name": args.config, "seed": args.seed, "psnr": result.psnr, "psnr_report": result.psnr_report,
                "ssim": result.ssim, "params": result.params, "train_seconds": result.train_seconds,
                "steps": result.steps, "precision": result.precision, "peak_rss_mb": peak_rss_mb()}, out / "result.json")
    layout.drop_resume()     # only needed to resume a killed run
    print(f"ablate2d@{layout.run}: PSNR {result.psnr:.3f} dB (report convention {result.psnr_report:.2f}), "
          f"SSIM {result.ssim:.4f}, {result.params} params, {result.train_seconds:.1f} s")


if __name__ == "__main__":
    stage_main(parser, configure, run)

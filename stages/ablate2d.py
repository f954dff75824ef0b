"""Stage ablate2d@<name>: fit data/image.png with the named config of ablate2d.configs (report Table 1 row)."""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.config import Ablate2DConfig, ConfigError, load_section
from nerfpipe.image2d import fit_image, read_image, save_image
from nerfpipe.utils import pick_device, write_json


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", required=True, help="a key of ablate2d.configs")
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--image", default="data/image.png")
    ap.add_argument("--out", default="runs/ablate2d")
    ap.add_argument("--log-dir", default="logs/ablate2d")
    ap.add_argument("--checkpoint-dir", default="checkpoints/ablate2d")
    args = ap.parse_args(argv)
    cfg = load_section(Ablate2DConfig, "ablate2d", params_file=args.params)
    if args.config not in cfg.configs:
        raise ConfigError(f"ablate2d.configs.{args.config}: no such config; defined: {', '.join(cfg.configs)}")
    model_cfg = cfg.configs[args.config]
    image = read_image(args.image)
    out = Path(args.out) / args.config
    ckpt = Path(args.checkpoint_dir) / f"{args.config}.pt"
    result = fit_image(image, model_cfg, cfg.train, device=pick_device(),
                       log_path=Path(args.log_dir) / f"{args.config}.tsv", checkpoint_path=ckpt)
    out.mkdir(parents=True, exist_ok=True)
    save_image(out / "recon.png", result.recon)
    write_json({"name": args.config, "psnr": result.psnr, "psnr_report": result.psnr_report, "ssim": result.ssim,
                "params": result.params, "train_seconds": result.train_seconds, "steps": result.steps}, out / "result.json")
    ckpt.unlink(missing_ok=True)  # only needed to resume a killed run
    print(f"ablate2d@{args.config}: PSNR {result.psnr:.3f} dB (report convention {result.psnr_report:.2f}), "
          f"SSIM {result.ssim:.4f}, {result.params} params, {result.train_seconds:.1f} s")


if __name__ == "__main__":
    main()

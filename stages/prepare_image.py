"""Stage prepare_image: a skimage.data image (or a file) resized to data.image_size, into data/image/."""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.fit2d import ImageDataConfig
from nerfpipe.images import load_source_image, save_png
from nerfpipe.utils import write_json


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="data/image")
    return ap


def configure(params, args) -> ImageDataConfig:
    return load_section(ImageDataConfig, "data", params, keys=("image", "image_size"))


def run(cfg: ImageDataConfig, args) -> None:
    img = load_source_image(cfg.image, cfg.image_size)
    save_png(Path(args.out) / "image.png", img)
    write_json({"source": cfg.image, "size": cfg.image_size}, Path(args.out) / "info.json")
    print(f"prepare_image: {cfg.image} -> {args.out}/image.png {img.shape}")


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage prepare_image: a skimage.data image (or a file) resized to data.image_size, into data/image/."""
from __future__ import annotations

import argparse

from nerfpipe.config.fit2d import ImageDataConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.params import load_section
from nerfpipe.image.io import load_source_image, save_png
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    return ap


def configure(params, args) -> ImageDataConfig:
    return load_section(ImageDataConfig, "data", params, keys=("image", "image_size"))


def run(cfg: ImageDataConfig, args) -> None:
    img = load_source_image(cfg.image, cfg.image_size)
    save_png(paths.IMAGE, img)
    write_json({"source": cfg.image, "size": cfg.image_size}, paths.IMAGE_INFO)
    print(f"prepare_image: {cfg.image} -> {paths.IMAGE} {img.shape}")


if __name__ == "__main__":
    stage_main(parser, configure, run)

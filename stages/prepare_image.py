"""Stage prepare_image: a skimage.data image (or a file) resized to data.image_size, written to data/image.png."""
from __future__ import annotations

import argparse

from nerfpipe.config import ImageDataConfig, load_params, build
from nerfpipe.image2d import load_source_image, save_image


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--out", default="data/image.png")
    args = ap.parse_args(argv)
    data = load_params(args.params).get("data", {})
    cfg = build(ImageDataConfig, {k: data[k] for k in ("image", "image_size") if k in data}, "data")
    img = load_source_image(cfg.image, cfg.image_size)
    save_image(args.out, img)
    print(f"prepare_image: {cfg.image} -> {args.out} {img.shape}")


if __name__ == "__main__":
    main()

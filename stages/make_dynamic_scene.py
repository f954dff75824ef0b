"""Stage make_dynamic_scene: render the procedural dynamic scene (or point at a real D-NeRF one) into data/scenes/dynamic."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config import DynamicSceneConfig, load_section
from nerfpipe.scenes.make import make_scene


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--out", default="data/scenes/dynamic")
    args = ap.parse_args(argv)
    cfg = load_section(DynamicSceneConfig, "data.dynamic", params_file=args.params)
    summary = make_scene(cfg, args.out, dynamic=True)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()

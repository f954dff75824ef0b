"""Stage make_dynamic_scene: render the procedural dynamic scene (or point at a real one) into data/scenes/dynamic."""
from __future__ import annotations

import argparse
import json

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.scenes import DynamicSceneConfig
from nerfpipe.scenes.make import make_scene


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="data/scenes/dynamic")
    return ap


def configure(params, args) -> DynamicSceneConfig:
    return load_section(DynamicSceneConfig, "data.dynamic", params)


def run(cfg: DynamicSceneConfig, args) -> None:
    print(json.dumps(make_scene(cfg, args.out, dynamic=True)))


if __name__ == "__main__":
    stage_main(parser, configure, run)

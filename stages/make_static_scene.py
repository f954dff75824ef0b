"""Stage make_static_scene: render the procedural static scene (or point at a real one) into data/scenes/static."""
from __future__ import annotations

import argparse
import json

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.scenes import StaticSceneConfig
from nerfpipe.scenes.make import make_scene


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="data/scenes/static")
    return ap


def configure(params, args) -> StaticSceneConfig:
    return load_section(StaticSceneConfig, "data.static", params)


def run(cfg: StaticSceneConfig, args) -> None:
    print(json.dumps(make_scene(cfg, args.out, dynamic=False)))


if __name__ == "__main__":
    stage_main(parser, configure, run)

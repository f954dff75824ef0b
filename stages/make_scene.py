"""Stage make_scene@<group>: render the procedural scene of data.<group> (static or dynamic), or check and point at
the real scene it names, into data/scenes/<group>."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config.scenes import SCENE_CONFIGS
from nerfpipe.core.params import load_section
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.scenes.make import make_scene


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--group", required=True, choices=list(SCENE_CONFIGS))
    return ap


def configure(params, args):
    return load_section(SCENE_CONFIGS[args.group], f"data.{args.group}", params)


def run(cfg, args) -> None:
    print(json.dumps(make_scene(cfg, paths.scene_dir(args.group), dynamic=args.group == "dynamic")))


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage scenes_figure: reports/figures/scenes.png (train views of both scenes and the dynamic motion masks)."""
from __future__ import annotations

import argparse

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.scenes.figure import scenes_figure


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--static", default="data/scenes/static")
    ap.add_argument("--dynamic", default="data/scenes/dynamic")
    ap.add_argument("--out", default="reports/figures/scenes.png")
    return ap


def configure(params, args) -> int:
    # shown at the smaller load resolution of the two scenes (a real 400 px scene as it is trained on)
    return min(load_section(SceneLoadConfig, key, params, keys=("resolution",), strict=False).resolution
               for key in ("data.static", "data.dynamic"))


def run(resolution: int, args) -> None:
    print(scenes_figure(args.static, args.dynamic, args.out, resolution=resolution))


if __name__ == "__main__":
    stage_main(parser, configure, run)

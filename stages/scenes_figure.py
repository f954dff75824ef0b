"""Stage scenes_figure: reports/figures/scenes.png (train views of both scenes and the dynamic motion masks)."""
from __future__ import annotations

import argparse

from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.params import load_section
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.reporting.scenes import scenes_figure


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> int:
    # shown at the smaller load resolution of the two scenes (a real 400 px scene as it is trained on)
    return min(load_section(SceneLoadConfig, key, params, keys=("resolution",), strict=False).resolution
               for key in ("data.static", "data.dynamic"))


def run(resolution: int, args) -> None:
    print(scenes_figure(paths.scene_dir("static"), paths.scene_dir("dynamic"), paths.FIGURES / "scenes.png",
                        resolution=resolution))


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage weightmap_mse: the MSE-patch weight map of report Sec. 5 from the pretrained model
weightmaps.mse.model of that seed: its squared error on every training frame, averaged per patch x patch block,
raised to the exponent, normalised over all training pixels. Figures: the map of a frame and pixels drawn from it."""
from __future__ import annotations

import argparse

from nerfpipe.config.finetune import MSEMapConfig
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_section
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.weightmaps import MapRun, mse_map


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, required=True, help="the seed of the pretrained run")
    return ap


def configure(params, args) -> MapRun:
    return MapRun(load_section(MSEMapConfig, "weightmaps.mse", params),
                  load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS))


def run(cfg: MapRun, args) -> None:
    mse_map(args.seed, cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

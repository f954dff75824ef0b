"""Stage weightmap_delta: the moving-region masks of report Sec. 6 from the pretrained D-NeRF
weightmaps.delta.model of that seed (the report's: per training pixel the sum of |dx|_1 over equally spaced points
of its ray, thresholded; and the variants of weightmaps.delta.variants), each scored against the ground-truth
motion masks where the scene has them (metrics/weightmaps/); the sampler draws from weightmaps.delta.mask."""
from __future__ import annotations

import argparse

from nerfpipe.config.finetune import DeltaMapConfig
from nerfpipe.config.scenes import TRAIN_LOAD_KEYS, SceneLoadConfig
from nerfpipe.core.params import load_section
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.weightmaps import MapRun, delta_mask


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, required=True, help="the seed of the pretrained run")
    return ap


def configure(params, args) -> MapRun:
    return MapRun(load_section(DeltaMapConfig, "weightmaps.delta", params),
                  load_section(SceneLoadConfig, "data.dynamic", params, keys=TRAIN_LOAD_KEYS))


def run(cfg: MapRun, args) -> None:
    delta_mask(args.seed, cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

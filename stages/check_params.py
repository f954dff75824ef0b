"""Stage check_params: every section of params.yaml and the references between them (a fine-tuning run of a model
that is not pretrained, a delta map from a model without a deformation, ...), before any other stage runs. Every
stage depends on its output, whose content never changes, so passing this check reruns nothing."""
from __future__ import annotations

import argparse

from nerfpipe.config.pipeline import check_all
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> list[str]:
    return check_all(params)


def run(sections: list[str], args) -> None:
    paths.PARAMS_OK.parent.mkdir(parents=True, exist_ok=True)
    paths.PARAMS_OK.write_text("params.yaml checked\n")
    print(f"check_params: {len(sections)} sections of params.yaml are consistent")


if __name__ == "__main__":
    stage_main(parser, configure, run)

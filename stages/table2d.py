"""Stage table2d: the ablate2d runs as reports/tables/ablation2d.csv (mean and std over seeds), one metrics file
per run under metrics/ablate2d/, and figures under reports/figures/ablate2d/."""
from __future__ import annotations

import argparse
from dataclasses import dataclass

from nerfpipe.config.fit2d import Fit2DModelConfig
from nerfpipe.core.params import build, load_list, member_names, section
from nerfpipe.fit2d.table import collect
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.reporting.fit2d import plot_reconstructions, plot_speed_accuracy


@dataclass(frozen=True)
class Table2DConfig:
    configs: dict[str, Fit2DModelConfig]
    seeds: tuple[int, ...]


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> Table2DConfig:
    # the model columns of the table come from the configs; the training knobs are not read here
    names = member_names("ablate2d.configs", params)
    configs = {n: build(Fit2DModelConfig, section(params, f"ablate2d.configs.{n}"), f"ablate2d.configs.{n}",
                        strict=True) for n in names}
    return Table2DConfig(configs, load_list("ablate2d.seeds", params))


def run(cfg: Table2DConfig, args) -> None:
    runs, figures = paths.RUNS / "ablate2d", paths.figure_dir("ablate2d")
    table = collect(cfg.configs, cfg.seeds, runs, paths.METRICS / "ablate2d")
    out = paths.table_file("ablation2d")
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.4f")
    plot_reconstructions(table, paths.IMAGE, runs, cfg.seeds[0], figures / "recon.png")
    plot_speed_accuracy(table, figures / "speed_accuracy.png")
    print(table.to_string(index=False))


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage table2d: the ablate2d runs as reports/tables/ablation2d.csv (mean and std over seeds), one metrics file
per run under metrics/ablate2d/, and figures under reports/figures/ablate2d/."""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from nerfpipe import ablation
from nerfpipe.cli import stage_main
from nerfpipe.config import build, load_list, member_names, section
from nerfpipe.config.fit2d import Fit2DModelConfig


@dataclass(frozen=True)
class Table2DConfig:
    configs: dict[str, Fit2DModelConfig]
    seeds: tuple[int, ...]


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", default="runs/ablate2d")
    ap.add_argument("--image", default="data/image/image.png")
    return ap


def configure(params, args) -> Table2DConfig:
    # the model columns of the table come from the configs; the training knobs are not read here
    names = member_names("ablate2d.configs", params)
    configs = {n: build(Fit2DModelConfig, section(params, f"ablate2d.configs.{n}"), f"ablate2d.configs.{n}",
                        strict=True) for n in names}
    return Table2DConfig(configs, load_list("ablate2d.seeds", params))


def run(cfg: Table2DConfig, args) -> None:
    table = ablation.collect(cfg.configs, cfg.seeds, args.runs, "metrics/ablate2d")
    Path("reports/tables").mkdir(parents=True, exist_ok=True)
    table.to_csv("reports/tables/ablation2d.csv", index=False, float_format="%.4f")
    ablation.plot_reconstructions(table, args.image, args.runs, cfg.seeds[0], "reports/figures/ablate2d/recon.png")
    ablation.plot_speed_accuracy(table, "reports/figures/ablate2d/speed_accuracy.png")
    print(table.to_string(index=False))


if __name__ == "__main__":
    stage_main(parser, configure, run)

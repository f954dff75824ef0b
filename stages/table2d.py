"""Stage table2d: the ablate2d runs as reports/tables/ablation2d.csv, metrics/ablate2d.json and two figures."""
from __future__ import annotations

import argparse

from nerfpipe import ablation
from nerfpipe.config import Ablate2DConfig, build, load_params


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--runs", default="runs/ablate2d")
    ap.add_argument("--image", default="data/image.png")
    args = ap.parse_args(argv)
    section = load_params(args.params).get("ablate2d", {})
    # only the configs are read here, so a training knob alone does not rerun this stage's params check
    configs = build(Ablate2DConfig, {"configs": section.get("configs")}, "ablate2d").configs
    table = ablation.collect(configs, args.runs)
    ablation.write_table(table, "reports/tables/ablation2d.csv", "metrics/ablate2d.json")
    ablation.plot_reconstructions(table, args.image, args.runs, "reports/figures/ablation2d_recon.png")
    ablation.plot_speed_accuracy(table, "reports/figures/ablation2d_speed_accuracy.png")
    print(table.to_string(index=False))


if __name__ == "__main__":
    main()

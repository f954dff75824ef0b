"""Stage report: reports/report.md (and the cross-pipeline figures under reports/figures/overview/) from the tables,
metrics and logs of this run. Reads only the report section of params.yaml, so a figure knob reruns only this."""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.cli import stage_main
from nerfpipe.config import load_section
from nerfpipe.config.report import ReportConfig
from nerfpipe.report import Inputs, build_report, data_summary


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="reports/report.md")
    return ap


def configure(params, args) -> ReportConfig:
    return load_section(ReportConfig, "report", params)


def run(cfg: ReportConfig, args) -> None:
    summary = data_summary(Path("data/image/info.json"), Path("data/scenes/static/scene_info.json"),
                           Path("data/scenes/dynamic/scene_info.json"))
    text = build_report(Inputs(), summary, psnr_levels=cfg.psnr_levels, dpi=cfg.dpi, width=cfg.figure_width)
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""Stage report: reports/report.md (and the cross-pipeline figures under reports/figures/overview/) from the tables,
metrics and logs of this run. Reads only the report section of params.yaml, so a figure knob reruns only this."""
from __future__ import annotations

import argparse

from nerfpipe.config.report import ReportConfig
from nerfpipe.core.params import load_section
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.pipeline.report import write_report


def parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(description=__doc__)


def configure(params, args) -> ReportConfig:
    return load_section(ReportConfig, "report", params)


def run(cfg: ReportConfig, args) -> None:
    write_report(cfg)


if __name__ == "__main__":
    stage_main(parser, configure, run)

"""The report stage as the pipeline runs it: reports/report.md from this workspace's outputs (their paths handed to
:mod:`nerfpipe.reporting`)."""
from __future__ import annotations

from nerfpipe.config.report import ReportConfig
from nerfpipe.pipeline import paths
from nerfpipe.reporting.inputs import Inputs
from nerfpipe.reporting.report import build_report, data_summary


def report_inputs() -> Inputs:
    return Inputs(tables=paths.TABLES, metrics=paths.METRICS, logs=paths.LOGS, figures=paths.FIGURES,
                  capacity=paths.CHOICE_DIR)


def write_report(cfg: ReportConfig) -> None:
    summary = data_summary(paths.IMAGE_INFO, paths.scene_dir("static") / paths.SCENE_INFO,
                           paths.scene_dir("dynamic") / paths.SCENE_INFO)
    text = build_report(report_inputs(), summary, cfg)
    paths.REPORT.parent.mkdir(parents=True, exist_ok=True)
    paths.REPORT.write_text(text)
    print(f"wrote {paths.REPORT}")

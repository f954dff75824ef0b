"""Stage report: reports/report.md from the tables and metrics of this run."""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.cli import stage_main
from nerfpipe.report import build_report, data_summary


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--tables", default="reports/tables")
    ap.add_argument("--out", default="reports/report.md")
    return ap


def configure(params, args) -> None:
    return None    # everything the report says comes from its input files


def run(cfg, args) -> None:
    summary = data_summary(Path("data/image/info.json"), Path("data/scenes/static/scene_info.json"),
                           Path("data/scenes/dynamic/scene_info.json"))
    Path(args.out).write_text(build_report(Path(args.tables), summary))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    stage_main(parser, configure, run)

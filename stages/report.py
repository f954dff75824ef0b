"""Stage report: reports/report.md from the tables and metrics of this run."""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.config import DynamicSceneConfig, ImageDataConfig, StaticSceneConfig, build, load_params, load_section
from nerfpipe.report import build_report


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--tables", default="reports/tables")
    ap.add_argument("--out", default="reports/report.md")
    args = ap.parse_args(argv)
    params = load_params(args.params)
    image = build(ImageDataConfig, {k: params["data"][k] for k in ("image", "image_size")}, "data")
    static = load_section(StaticSceneConfig, "data.static", params)
    dynamic = load_section(DynamicSceneConfig, "data.dynamic", params)
    summary = {"2D image": f"{image.image} at {image.image_size} px",
               "static scene": f"{static.source} at {static.resolution} px",
               "dynamic scene": f"{dynamic.source} at {dynamic.resolution} px (test split: {dynamic.test_split})"}
    Path(args.out).write_text(build_report(Path(args.tables), summary))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

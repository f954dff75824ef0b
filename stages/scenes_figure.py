"""Stage scenes_figure: reports/figures/scenes.png (train views of both scenes and the dynamic motion masks)."""
from __future__ import annotations

import argparse

from nerfpipe.config import DynamicSceneConfig, StaticSceneConfig, load_section
from nerfpipe.scenes.figure import scenes_figure


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--static", default="data/scenes/static")
    ap.add_argument("--dynamic", default="data/scenes/dynamic")
    ap.add_argument("--out", default="reports/figures/scenes.png")
    args = ap.parse_args(argv)
    # the load resolution of each scene (a real 400 px scene is shown as it is trained on)
    res = min(load_section(StaticSceneConfig, "data.static", params_file=args.params).resolution,
              load_section(DynamicSceneConfig, "data.dynamic", params_file=args.params).resolution)
    print(scenes_figure(args.static, args.dynamic, args.out, resolution=res))


if __name__ == "__main__":
    main()

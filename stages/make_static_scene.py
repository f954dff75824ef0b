"""Stage make_static_scene: render the procedural static scene (or point at a real one) into data/scenes/static."""
from __future__ import annotations

import argparse
import json

from nerfpipe.config import StaticSceneConfig, load_section
from nerfpipe.scenes.make import make_scene


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--out", default="data/scenes/static")
    args = ap.parse_args(argv)
    cfg = load_section(StaticSceneConfig, "data.static", params_file=args.params)
    summary = make_scene(cfg, args.out, dynamic=False)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()

"""Stage logic for make_static_scene / make_dynamic_scene: render the procedural scene, or point at real data."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from nerfpipe.config import PROCEDURAL, DynamicSceneConfig, StaticSceneConfig
from nerfpipe.data.loader import POINTER_FILE, load_scene, read_transforms
from nerfpipe.scenes.writer import write_procedural_scene
from nerfpipe.utils import write_json


def make_scene(cfg: StaticSceneConfig | DynamicSceneConfig, out_dir: str | Path, *, dynamic: bool,
               progress: bool = True) -> dict:
    """Fill ``out_dir`` (replaced) and return a summary (also written as ``scene_info.json``)."""
    out = Path(out_dir)
    if cfg.source == PROCEDURAL:
        return write_procedural_scene(out, dynamic=dynamic, resolution=cfg.resolution, n_train=cfg.n_train,
                                      n_val=cfg.n_val, n_test=cfg.n_test, seed=cfg.seed,
                                      supersample=cfg.supersample, progress=progress)
    src = Path(cfg.source).resolve()
    # check the real data now (JSON, times, one image per split) so a broken source fails here, not in training
    counts = {}
    for split in ("train", "val", "test"):
        meta = read_transforms(src / f"transforms_{split}.json", require_time=dynamic)
        counts[split] = len(meta["frames"])
    load_scene(src, "train", resolution=cfg.resolution, indices=[0], require_time=dynamic)
    load_scene(src, "test", resolution=cfg.resolution, indices=[0], test_split=cfg.test_split, require_time=dynamic)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    # relative to the pointer's folder, so the checkout can move
    write_json({"root": os.path.relpath(src, out.resolve()), "test_split": cfg.test_split}, out / POINTER_FILE)
    summary = {"kind": "dynamic" if dynamic else "static", "source": cfg.source, "counts": counts,
               "test_split": cfg.test_split, "load_resolution": cfg.resolution}
    write_json(summary, out / "scene_info.json")
    return summary

"""What make_scene@<group> does: render the procedural scene, or point at real data."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

from nerfpipe.config.scenes import PROCEDURAL, DynamicSceneConfig, StaticSceneConfig
from nerfpipe.core.files import write_json
from nerfpipe.data.loader import POINTER_FILE, load_scene, read_transforms
from nerfpipe.scenes.writer import write_procedural_scene


def make_scene(cfg: StaticSceneConfig | DynamicSceneConfig, out_dir: str | Path, *, dynamic: bool,
               progress: bool = True) -> dict:
    """Fill ``out_dir`` (replaced) and return a summary (``scene_info.json`` holds it without timings).

    A real source is checked (JSON of every split, times, one image of train and of the test split) but not
    copied: ``scene.json`` points at it. ``test_split`` is checked here but not written, so choosing another test
    split leaves this folder (and every training run that depends on it) unchanged."""
    out = Path(out_dir)
    if cfg.source == PROCEDURAL:
        return write_procedural_scene(out, dynamic=dynamic, resolution=cfg.resolution, n_train=cfg.n_train,
                                      n_val=cfg.n_val, n_test=cfg.n_test, seed=cfg.seed,
                                      supersample=cfg.supersample, progress=progress, **cfg.procedural_kwargs())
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
    # relative to the pointer's folder, so the checkout (or a DVC experiment's copy of it) can move
    write_json({"root": os.path.relpath(src, out.resolve())}, out / POINTER_FILE)
    summary = {"kind": "dynamic" if dynamic else "static", "source": cfg.source, "counts": counts,
               "load_resolution": cfg.resolution}
    write_json(summary, out / "scene_info.json")
    return summary

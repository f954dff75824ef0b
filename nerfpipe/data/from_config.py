"""Load a scene split as the params describe it (resolution, background, which file split is "test")."""
from __future__ import annotations

from pathlib import Path

from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.data.loader import SceneData, load_scene


def load_split(cfg: SceneLoadConfig, scene_dir: str | Path, split: str, *, dynamic: bool,
               max_frames: int | None = None, spread_frames: int | None = None) -> SceneData:
    """``scene_dir`` is a make_*_scene output (a rendered scene, or a pointer to real data read in place).
    "test" reads ``cfg.test_split`` ("val" for the D-NeRF lego); train and val do not depend on it. ``max_frames``:
    the first frames only; ``spread_frames``: that many spread over the split."""
    if split == "test" and cfg.test_split is None:
        raise ValueError("loading the test split needs test_split in the scene load config")
    return load_scene(scene_dir, split, resolution=cfg.resolution, white_background=cfg.white_background,
                      test_split=cfg.test_split or "test", max_frames=max_frames, spread_frames=spread_frames,
                      require_time=dynamic, load_masks=dynamic)

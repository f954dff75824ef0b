"""Load a scene split as the params describe it (resolution, background, which file split is "test")."""
from __future__ import annotations

from pathlib import Path

from nerfpipe.config import DynamicSceneConfig, StaticSceneConfig
from nerfpipe.data.loader import SceneData, load_scene


def load_split(cfg: StaticSceneConfig | DynamicSceneConfig, scene_dir: str | Path, split: str, *,
               max_frames: int | None = None) -> SceneData:
    """``scene_dir`` is a make_*_scene output (a rendered scene, or a pointer to real data read in place)."""
    dynamic = isinstance(cfg, DynamicSceneConfig)
    return load_scene(scene_dir, split, resolution=cfg.resolution, white_background=cfg.white_background,
                      test_split=cfg.test_split, max_frames=max_frames, require_time=dynamic, load_masks=dynamic)

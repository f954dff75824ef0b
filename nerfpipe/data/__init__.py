"""Scene loading (Blender / D-NeRF JSON, real or procedural)."""
from nerfpipe.data.loader import (DEFAULT_FAR, DEFAULT_NEAR, POINTER_FILE, SceneData, SceneError, area_resize,
                                  file_split_for, load_scene, read_transforms, resize_rgba, resolve_scene_root)

__all__ = ["DEFAULT_FAR", "DEFAULT_NEAR", "POINTER_FILE", "SceneData", "SceneError", "area_resize",
           "file_split_for", "load_scene", "read_transforms", "resize_rgba", "resolve_scene_root"]

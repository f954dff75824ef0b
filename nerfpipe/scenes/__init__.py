"""Procedural NeRF scenes rendered exactly (ray-primitive intersections) in numpy."""
from nerfpipe.scenes.cameras import DEFAULT_CAMERA_ANGLE_X, circle_poses, look_at, random_hemisphere_poses
from nerfpipe.scenes.scene import (Hit, Light, Material, Motion, Primitive, Scene, build_scene, motion_mask,
                                   primitive_ids, render_rgba, rotation_matrix, subpixel_offsets)
from nerfpipe.scenes.writer import write_procedural_scene

__all__ = ["DEFAULT_CAMERA_ANGLE_X", "circle_poses", "look_at", "random_hemisphere_poses", "Hit", "Light",
           "Material", "Motion", "Primitive", "Scene", "build_scene", "motion_mask", "primitive_ids",
           "render_rgba", "rotation_matrix", "subpixel_offsets", "write_procedural_scene"]

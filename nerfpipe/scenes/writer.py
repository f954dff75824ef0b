"""Write a procedural scene to disk in the nerf_synthetic (static) or D-NeRF (dynamic) layout.

``transforms_{train,val,test}.json`` + ``{split}/r_<i>.png`` (8-bit RGBA); dynamic scenes add ``"time"``
to each frame, ``masks/{split}/r_<i>.png`` (uint8 0/255, 255 where the pixel-centre ray first hits a
moving part) and ``motion.json`` (hinge, axis, angle formula and parameters, per-frame angles).
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from nerfpipe.core.files import write_json
from nerfpipe.core.measure import progress_bar, timer
from nerfpipe.nerf.cameras import (
    DEFAULT_CAMERA_ANGLE_X,
    DEFAULT_RADIUS,
    circle_poses,
    focal_from_camera_angle,
    random_hemisphere_poses,
)
from nerfpipe.scenes.scene import Scene, build_scene, motion_mask, primitive_ids, render_rgba

SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class SplitPlan:
    poses: np.ndarray          # (N, 4, 4)
    times: np.ndarray | None   # (N,) or None for a static scene


def frame_times(split: str, n: int, n_train: int) -> np.ndarray:
    """Train times are evenly spaced from 0.0 to 1.0 in order; val/test times fall between train times."""
    if split == "train":
        return np.linspace(0.0, 1.0, n) if n > 1 else np.zeros(n)
    gaps = max(n_train - 1, 1)
    # midpoints of the gaps between train times (never equal to a train time), spread over [0, 1]
    shift = 0.5 if split == "test" else 0.25
    idx = np.round(np.linspace(0, gaps - 1, n)).astype(int) if n > 1 else np.array([gaps // 2] * n, dtype=int)
    return (idx + shift) / gaps


def plan_cameras(n_train: int, n_val: int, n_test: int, seed: int, dynamic: bool,
                 radius: float = DEFAULT_RADIUS) -> dict[str, SplitPlan]:
    rng = np.random.default_rng(seed)
    train = random_hemisphere_poses(n_train, rng, radius=radius)
    val = random_hemisphere_poses(n_val, rng, radius=radius)
    test = circle_poses(n_test, radius=radius, elevation_deg=30.0, phase_deg=-90.0)
    counts = {"train": n_train, "val": n_val, "test": n_test}
    poses = {"train": train, "val": val, "test": test}
    return {s: SplitPlan(poses[s], frame_times(s, counts[s], n_train) if dynamic else None) for s in SPLITS}


def _to_uint8(x: np.ndarray) -> np.ndarray:
    return np.clip(np.round(x * 255.0), 0, 255).astype(np.uint8)


def write_procedural_scene(out_dir: str | Path, *, dynamic: bool, resolution: int = 100, n_train: int = 100,
                           n_val: int = 8, n_test: int = 8, seed: int = 0, supersample: int = 2,
                           camera_angle_x: float = DEFAULT_CAMERA_ANGLE_X, camera_radius: float = DEFAULT_RADIUS,
                           arm: str = "thin", motion: dict | None = None, progress: bool = True) -> dict:
    """Render the default procedural scene into ``out_dir`` (replaced); returns a summary. The folder's content
    depends only on the arguments (byte-identical when rerun); the render time is in the returned summary only.
    ``arm`` and ``motion`` (``profile``, ``amplitude_deg``, ``cycles``) are :func:`build_scene`'s."""
    out = Path(out_dir)
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    scene: Scene = build_scene(dynamic=dynamic, arm=arm, **(motion or {}))
    H = W = int(resolution)
    focal = focal_from_camera_angle(W, camera_angle_x)
    plans = plan_cameras(n_train, n_val, n_test, seed, dynamic, camera_radius)
    motion = scene.motions.get("arm") if dynamic else None
    angles: dict[str, list[float]] = {}
    total = sum(len(p.poses) for p in plans.values())
    bar = progress_bar(total, f"render {'dynamic' if dynamic else 'static'} {W}px", enabled=progress)
    with timer() as t:
        for split, plan in plans.items():
            (out / split).mkdir()
            if dynamic:
                (out / "masks" / split).mkdir(parents=True)
            frames = []
            for i, c2w in enumerate(plan.poses):
                time = float(plan.times[i]) if plan.times is not None else 0.0
                rgba = render_rgba(scene, H, W, focal, c2w, time, supersample)
                iio.imwrite(out / split / f"r_{i}.png", _to_uint8(rgba))
                frame = {"file_path": f"./{split}/r_{i}", "rotation": 2 * math.pi / max(len(plan.poses), 1)}
                if dynamic:
                    frame["time"] = time
                    mask = motion_mask(scene, H, W, focal, c2w, time, ids=primitive_ids(scene, H, W, focal, c2w, time))
                    iio.imwrite(out / "masks" / split / f"r_{i}.png", mask.astype(np.uint8) * 255)
                frame["transform_matrix"] = c2w.tolist()
                frames.append(frame)
                bar.update(1)
            write_json({"camera_angle_x": camera_angle_x, "frames": frames}, out / f"transforms_{split}.json")
            if motion is not None:
                angles[split] = [motion.angle(f["time"]) for f in frames]
    bar.close()
    summary = {"kind": "dynamic" if dynamic else "static", "source": "procedural", "resolution": W,
               "supersample": supersample,
               "counts": {s: len(p.poses) for s, p in plans.items()}, "seed": seed,
               "extent": round(scene.extent(0.0), 4)}
    if motion is not None:
        rec = motion.record()
        rec["part"] = "arm"
        rec["moving_primitives"] = [scene.primitives[k].name for k in scene.moving_ids]
        rec["moving_ids"] = scene.moving_ids
        rec["frame_angles"] = angles
        write_json(rec, out / "motion.json")
        summary["extent"] = round(max(scene.extent(tt) for tt in np.linspace(0, 1, 21)), 4)
    write_json(summary, out / "scene_info.json")
    return {**summary, "render_seconds": round(t["seconds"], 2)}

"""One reader for Blender (nerf_synthetic) and D-NeRF scenes, real or procedural.

Layout: ``transforms_{train,val,test}.json`` beside ``{split}/``; each frame's ``file_path`` + ``.png``
names its RGBA image (so unpadded and padded names both work). D-NeRF frames carry ``"time"`` in [0, 1].
Procedural dynamic scenes also have ``masks/{split}/<name>.png``. A folder may instead hold a pointer
``scene.json`` = ``{"root": <path>}`` (a relative root is relative to that folder), so real data is read in place.

All checks on JSON, frames and file presence run before any image is decoded.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import imageio.v3 as iio
import numpy as np

from nerfpipe.core.errors import UserError

POINTER_FILE = "scene.json"
SPLITS = ("train", "val", "test")
DEFAULT_NEAR, DEFAULT_FAR = 2.0, 6.0


class SceneError(UserError, ValueError):
    """A scene folder, transforms JSON or image that is missing or malformed."""


@dataclass(frozen=True)
class SceneData:
    images: np.ndarray            # (N, H, W, 3) float32 in [0, 1], composited on white (white_background) or black
    alpha: np.ndarray             # (N, H, W) float32
    poses: np.ndarray             # (N, 4, 4) float32 camera-to-world (OpenGL/Blender convention)
    focal: float                  # pixels, at the loaded resolution
    H: int
    W: int
    times: np.ndarray | None      # (N,) float32 in [0, 1], or None for a static scene
    masks: np.ndarray | None      # (N, H, W) bool motion masks (procedural dynamic scenes), else None
    file_paths: tuple[str, ...]   # absolute PNG paths
    frame_indices: tuple[int, ...]  # indices of the loaded frames in the JSON's frame list
    split: str                    # logical split asked for
    file_split: str               # split whose files were read (test -> val for the D-NeRF lego)
    root: Path
    camera_angle_x: float
    white_background: bool
    near: float = DEFAULT_NEAR
    far: float = DEFAULT_FAR

    def __len__(self) -> int:
        return int(self.images.shape[0])

    @property
    def is_dynamic(self) -> bool:
        return self.times is not None

    def as_torch(self, device="cpu") -> dict:
        """images, alpha, poses (and times, masks when present) as torch tensors on ``device``."""
        import torch
        out = {"images": torch.from_numpy(self.images).to(device), "alpha": torch.from_numpy(self.alpha).to(device),
               "poses": torch.from_numpy(self.poses).to(device)}
        if self.times is not None:
            out["times"] = torch.from_numpy(self.times).to(device)
        if self.masks is not None:
            out["masks"] = torch.from_numpy(self.masks).to(device)
        return out


def resolve_scene_root(path: str | Path) -> Path:
    """The folder holding transforms_*.json: ``path`` itself, or where its ``scene.json`` pointer points."""
    path = Path(path)
    if not path.is_dir():
        raise SceneError(f"{path}: scene folder not found")
    pointer = path / POINTER_FILE
    if pointer.is_file():
        try:
            data = json.loads(pointer.read_text())
        except json.JSONDecodeError as exc:
            raise SceneError(f"{pointer}: not valid JSON: {exc}") from exc
        if not isinstance(data, dict) or not isinstance(data.get("root"), str):
            raise SceneError(f"{pointer}: expected an object with a string 'root'")
        target = Path(data["root"])
        path = target if target.is_absolute() else (pointer.parent / target)
        if not path.is_dir():
            raise SceneError(f"{pointer}: root {data['root']!r} -> {path}: scene folder not found")
    return path.resolve()


def file_split_for(split: str, test_split: str = "test") -> str:
    """The on-disk split read for logical ``split``: "test" reads ``test_split`` ("val" for the D-NeRF lego)."""
    if split not in SPLITS:
        raise SceneError(f"split must be one of {', '.join(SPLITS)}, got {split!r}")
    if test_split not in ("val", "test"):
        raise SceneError(f"test_split must be 'val' or 'test', got {test_split!r}")
    return test_split if split == "test" else split


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def read_transforms(json_path: Path, *, require_time: bool = False) -> dict:
    """Parse and validate a transforms JSON: returns camera_angle_x, frames, poses (N,4,4) and times or None."""
    if not json_path.is_file():
        raise SceneError(f"{json_path}: transforms file not found")
    try:
        meta = json.loads(json_path.read_text())
    except json.JSONDecodeError as exc:
        raise SceneError(f"{json_path}: not valid JSON: {exc}") from exc
    if not isinstance(meta, dict):
        raise SceneError(f"{json_path}: expected a JSON object with 'camera_angle_x' and 'frames'")
    if "camera_angle_x" not in meta:
        raise SceneError(f"{json_path}: missing 'camera_angle_x'")
    cax = meta["camera_angle_x"]
    if not _is_number(cax) or not 0 < cax < math.pi:
        raise SceneError(f"{json_path}: camera_angle_x must be a number in (0, pi), got {cax!r}")
    frames = meta.get("frames")
    if frames is None:
        raise SceneError(f"{json_path}: missing 'frames'")
    if not isinstance(frames, list) or not frames:
        raise SceneError(f"{json_path}: 'frames' must be a non-empty list, got {type(frames).__name__} "
                         f"of length {len(frames) if hasattr(frames, '__len__') else '?'}")
    poses, times = [], []
    n_timed = 0
    for i, fr in enumerate(frames):
        where = f"{json_path}: frame {i}"
        if not isinstance(fr, dict):
            raise SceneError(f"{where}: expected an object, got {type(fr).__name__}")
        if not isinstance(fr.get("file_path"), str):
            raise SceneError(f"{where}: missing 'file_path' (a string)")
        if "transform_matrix" not in fr:
            raise SceneError(f"{where} ({fr['file_path']}): missing 'transform_matrix'")
        try:
            m = np.asarray(fr["transform_matrix"], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise SceneError(f"{where}: transform_matrix is not a numeric matrix: {exc}") from exc
        if m.shape != (4, 4):
            raise SceneError(f"{where} ({fr['file_path']}): transform_matrix must be 4x4, got shape {m.shape}")
        if not np.isfinite(m).all():
            raise SceneError(f"{where}: transform_matrix has non-finite entries")
        det = float(np.linalg.det(m[:3, :3]))
        if abs(det) < 1e-6:
            raise SceneError(f"{where} ({fr['file_path']}): transform_matrix is not invertible (the rotation part has "
                             f"determinant {det:.3g}); a camera-to-world pose needs a rotation")
        poses.append(m)
        if "time" in fr:
            t = fr["time"]
            if not _is_number(t) or not 0.0 <= t <= 1.0:
                raise SceneError(f"{where} ({fr['file_path']}): time must be a number in [0, 1], got {t!r}")
            n_timed += 1
            times.append(float(t))
        elif require_time:
            raise SceneError(f"{where} ({fr['file_path']}): missing 'time' (required for a dynamic scene)")
    if 0 < n_timed < len(frames):
        missing = next(i for i, fr in enumerate(frames) if "time" not in fr)
        raise SceneError(f"{json_path}: frame {missing} has no 'time' but {n_timed} other frames do")
    return {"camera_angle_x": float(cax), "frames": frames, "poses": np.stack(poses),
            "times": np.asarray(times, dtype=np.float64) if n_timed else None}


def _area_matrix(n_in: int, n_out: int) -> np.ndarray:
    """(n_out, n_in) weights of exact area averaging: output cell k covers input [k, k+1) * n_in / n_out."""
    edges = np.arange(n_out + 1) * (n_in / n_out)
    lo, hi = edges[:-1, None], edges[1:, None]
    px = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, px + 1) - np.maximum(lo, px), 0.0, None)
    return overlap / overlap.sum(axis=1, keepdims=True)


def area_resize(x: np.ndarray, H: int, W: int, channels: bool = True) -> np.ndarray:
    """Area-average resize (exact box filter, any ratio) of (..., h, w, C) arrays, or (..., h, w) if not
    ``channels``, to (H, W)."""
    h, w = (x.shape[-3], x.shape[-2]) if channels else (x.shape[-2], x.shape[-1])
    if (h, w) == (H, W):
        return x
    Ah, Aw = _area_matrix(h, H), _area_matrix(w, W)
    if channels:
        return np.einsum("Hh,...hwc,Ww->...HWc", Ah, x, Aw, optimize=True)
    return np.einsum("Hh,...hw,Ww->...HW", Ah, x, Aw, optimize=True)


def resize_rgba(rgba: np.ndarray, H: int, W: int) -> np.ndarray:
    """Area-resize straight-alpha RGBA (..., h, w, 4) in premultiplied alpha (average rgb*a, average a, divide)."""
    if rgba.shape[-3:-1] == (H, W):
        return rgba
    a = rgba[..., 3:4]
    pm = area_resize(np.concatenate([rgba[..., :3] * a, a], axis=-1), H, W)
    a_out = pm[..., 3:4]
    rgb = np.where(a_out > 0, pm[..., :3] / np.maximum(a_out, 1e-12), 0.0)
    return np.concatenate([rgb, a_out], axis=-1)


def _read_png(path: Path) -> np.ndarray:
    """RGBA float32 in [0, 1] from an 8- or 16-bit image that is grey, grey + alpha, RGB or RGBA."""
    try:
        img = iio.imread(path)
    except Exception as exc:  # imageio raises many kinds for a file that is not an image
        raise SceneError(f"{path}: not a readable image ({type(exc).__name__}: {exc})") from exc
    if img.ndim == 2:
        img = img[..., None]
    if img.ndim != 3 or img.shape[-1] not in (1, 2, 3, 4):
        raise SceneError(f"{path}: expected a grey, grey + alpha, RGB or RGBA image, got shape {img.shape}")
    if img.dtype not in (np.uint8, np.uint16):
        raise SceneError(f"{path}: expected 8- or 16-bit samples, got {img.dtype}")
    img = img.astype(np.float32) / (65535.0 if img.dtype == np.uint16 else 255.0)
    colour, alpha = (img[..., :1], img[..., 1:]) if img.shape[-1] in (1, 2) else (img[..., :3], img[..., 3:])
    if colour.shape[-1] == 1:
        colour = np.repeat(colour, 3, axis=-1)
    if alpha.shape[-1] == 0:
        alpha = np.ones_like(colour[..., :1])
    return np.concatenate([colour, alpha], axis=-1)


def _image_size(path: Path) -> tuple[int, int]:
    try:
        props = iio.improps(path)
    except Exception as exc:  # a truncated or foreign file
        raise SceneError(f"{path}: not a readable image ({type(exc).__name__}: {exc})") from exc
    return int(props.shape[0]), int(props.shape[1])


def spread(n: int, k: int) -> list[int]:
    """``min(k, n)`` distinct indices into ``range(n)``, evenly spaced, 0 and n - 1 among them (k >= 2)."""
    if k < 1:
        raise SceneError(f"spread_frames must be >= 1, got {k!r}")
    if k >= n:
        return list(range(n))
    return [round(i * (n - 1) / (k - 1)) for i in range(k)] if k > 1 else [0]


def load_scene(root: str | Path, split: str, *, resolution: int | None = None, white_background: bool = True,
               test_split: str = "test", indices: Sequence[int] | None = None,
               max_frames: int | None = None, spread_frames: int | None = None, require_time: bool = False,
               load_masks: bool = True, near: float = DEFAULT_NEAR, far: float = DEFAULT_FAR) -> SceneData:
    """Load logical ``split`` ("train" | "val" | "test") of a Blender / D-NeRF scene.

    resolution: output width in pixels (height keeps the aspect ratio); None keeps the native size.
      Downsampling is an exact area average in premultiplied alpha; the focal length is scaled.
    test_split: which file split "test" reads ("test", or "val" for the D-NeRF lego).
    indices / max_frames: load only these frames (indices into the JSON's frame list) / the first ones.
    spread_frames: that many frames evenly spread over the split, its first and last included (a test subset that
      covers every side of the object: lego's 200 test views circle it).
    require_time: every frame must carry "time" (a dynamic scene).
    white_background: composite on white ``rgb*a + (1-a)``; False composites on black (``rgb*a``).
    """
    base = resolve_scene_root(root)
    fsplit = file_split_for(split, test_split)
    json_path = base / f"transforms_{fsplit}.json"
    meta = read_transforms(json_path, require_time=require_time)
    frames = meta["frames"]
    n_all = len(frames)
    if indices is not None:
        idx = [int(i) for i in indices]
        bad = [i for i in idx if not 0 <= i < n_all]
        if bad:
            raise SceneError(f"{json_path}: frame indices {bad} out of range for {n_all} frames")
    else:
        idx = list(range(n_all))
    if max_frames is not None:
        if max_frames < 1:
            raise SceneError(f"max_frames must be >= 1, got {max_frames!r}")
        idx = idx[:max_frames]
    if spread_frames is not None:
        idx = [idx[i] for i in spread(len(idx), spread_frames)]
    if not idx:
        raise SceneError(f"{json_path}: no frames selected")
    # file_path + ".png" (unpadded train/val and padded test names of the D-NeRF lego both just work)
    paths = [(base / (fp if fp.endswith(".png") else fp + ".png")).resolve()
             for fp in (frames[i]["file_path"] for i in idx)]
    for i, p in zip(idx, paths):
        if not p.is_file():
            raise SceneError(f"{json_path}: frame {i}: image {p} not found (file_path {frames[i]['file_path']!r})")
    sizes = [_image_size(p) for p in paths]
    for i, p, s in zip(idx, paths, sizes):
        if s != sizes[0]:
            raise SceneError(f"{p}: image size {s[1]}x{s[0]} (WxH) differs from {sizes[0][1]}x{sizes[0][0]} "
                             f"of {paths[0]} (frame {i} of {json_path})")
    h0, w0 = sizes[0]
    if resolution is None:
        H, W = h0, w0
    else:
        if int(resolution) != resolution or resolution < 1:
            raise SceneError(f"resolution must be a positive integer, got {resolution!r}")
        if resolution > w0:
            raise SceneError(f"resolution {resolution} exceeds the native width {w0} of {base} (no upsampling)")
        W = int(resolution)
        H = max(1, int(round(h0 * W / w0)))
    mask_paths = None
    masks_dir = base / "masks" / fsplit
    if load_masks and masks_dir.is_dir():
        mask_paths = [masks_dir / p.name for p in paths]
        for i, mp in zip(idx, mask_paths):
            if not mp.is_file():
                raise SceneError(f"{masks_dir}: mask {mp.name} for frame {i} not found")
    # heavy part: decode, resize, composite
    rgba = np.stack([resize_rgba(_read_png(p), H, W) for p in paths]).astype(np.float32)
    alpha = rgba[..., 3]
    # composite on the background: white rgb*a + (1-a), or black rgb*a (= the premultiplied colour)
    rgb = rgba[..., :3] * alpha[..., None]
    if white_background:
        rgb = rgb + (1.0 - alpha[..., None])
    masks = None
    if mask_paths is not None:
        m = np.stack([(iio.imread(mp) > 127) for mp in mask_paths]).astype(np.float32)
        if m.ndim == 4:
            m = m[..., 0]
        masks = area_resize(m, H, W, channels=False) >= 0.5
    focal = 0.5 * w0 / math.tan(0.5 * meta["camera_angle_x"]) * (W / w0)
    times = None if meta["times"] is None else meta["times"][idx].astype(np.float32)
    return SceneData(images=np.ascontiguousarray(rgb, dtype=np.float32), alpha=np.ascontiguousarray(alpha),
                     poses=meta["poses"][idx].astype(np.float32), focal=float(focal), H=H, W=W, times=times,
                     masks=masks, file_paths=tuple(str(p) for p in paths), frame_indices=tuple(idx),
                     split=split, file_split=fsplit, root=base, camera_angle_x=meta["camera_angle_x"],
                     white_background=white_background, near=near, far=far)

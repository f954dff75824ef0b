"""Images as float arrays in [0, 1]: 8-bit PNG files, and the 2D fit's source image (skimage.data or a file)."""
from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

from nerfpipe.core.params import ConfigError


def to_uint8(img: np.ndarray) -> np.ndarray:
    """[0, 1] float -> uint8, rounding to the nearest level (values outside [0, 1] are clipped)."""
    return (np.clip(np.asarray(img, dtype=np.float32), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def save_png(path: str | Path, img: np.ndarray) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, to_uint8(img))


def read_rgb_png(path: str | Path) -> np.ndarray:
    """An 8-bit RGB PNG as float32 (H, W, 3) in [0, 1]."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: image not found (did the stage that writes it run?)")
    img = np.asarray(iio.imread(path))
    if img.ndim != 3 or img.shape[-1] != 3 or img.dtype != np.uint8:
        raise ValueError(f"{path}: expected an 8-bit RGB image, got shape {img.shape} dtype {img.dtype}")
    return img.astype(np.float32) / 255.0


# skimage.data images that ship inside the wheel (no download); lfw_subset is a stack, not one image.
SKIMAGE_IMAGES = ("astronaut", "binary_blobs", "brick", "camera", "cat", "cell", "checkerboard", "chelsea", "clock",
                  "coffee", "coins", "colorwheel", "grass", "gravel", "horse", "hubble_deep_field",
                  "immunohistochemistry", "logo", "microaneurysms", "moon", "page", "retina", "rocket",
                  "shepp_logan_phantom", "text")


def load_source_image(source: str, size: int) -> np.ndarray:
    """A ``skimage.data`` name or an image path, as float32 RGB in [0, 1], resized (area-averaged) to ``size`` x ``size``."""
    import skimage.data
    from skimage.transform import resize

    path = Path(source)
    if path.suffix and path.is_file():
        try:
            img = iio.imread(path)
        except Exception as exc:  # imageio raises many kinds for a file that is not an image
            raise ConfigError(f"data.image: {source!r} is not a readable image ({type(exc).__name__}: {exc})") from exc
    elif path.suffix:
        raise ConfigError(f"data.image: file {source!r} not found (give a skimage.data name or an existing image path)")
    elif source in SKIMAGE_IMAGES:
        img = getattr(skimage.data, source)()
    else:
        raise ConfigError(f"data.image: {source!r} is neither an image file nor a skimage.data image; "
                          f"allowed names: {', '.join(SKIMAGE_IMAGES)}")
    img = np.asarray(img)
    if img.ndim == 2:
        img = np.stack([img] * 3, axis=-1)
    if img.ndim != 3 or img.shape[-1] not in (3, 4):
        raise ValueError(f"data.image {source!r}: expected an (H, W), (H, W, 3) or (H, W, 4) image, got shape {img.shape}")
    if img.dtype == np.uint8:
        img = img.astype(np.float32) / 255.0
    elif img.dtype == np.uint16:
        img = img.astype(np.float32) / 65535.0
    else:
        img = img.astype(np.float32)
    if img.shape[-1] == 4:  # composite on white, like the NeRF data
        img = img[..., :3] * img[..., 3:] + (1.0 - img[..., 3:])
    img = _center_square(img)
    out = resize(img, (size, size), order=1, anti_aliasing=True, preserve_range=True)
    return np.clip(out, 0.0, 1.0).astype(np.float32)


def _center_square(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    s = min(h, w)
    top, left = (h - s) // 2, (w - s) // 2
    return img[top:top + s, left:left + s]

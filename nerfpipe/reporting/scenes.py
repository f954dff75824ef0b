"""The scenes figure: a few train views of the static and the dynamic scene, and the dynamic motion masks."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from nerfpipe.data.loader import load_scene, read_transforms, resolve_scene_root


def _spread(n_all: int, k: int) -> list[int]:
    return sorted({int(round(x)) for x in np.linspace(0, n_all - 1, k)})


def scenes_figure(static_dir: str | Path, dynamic_dir: str | Path, out_png: str | Path, n_views: int = 4,
                  resolution: int | None = None) -> Path:
    static_root = resolve_scene_root(static_dir)
    dyn_root = resolve_scene_root(dynamic_dir)
    n_s = len(read_transforms(static_root / "transforms_train.json")["frames"])
    n_d = len(read_transforms(dyn_root / "transforms_train.json")["frames"])
    st = load_scene(static_dir, "train", resolution=resolution, indices=_spread(n_s, n_views))
    dy = load_scene(dynamic_dir, "train", resolution=resolution, indices=_spread(n_d, n_views))
    rows = 3 if dy.masks is not None else 2
    fig, axes = plt.subplots(rows, n_views, figsize=(2.2 * n_views, 2.3 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for k in range(min(n_views, len(st))):
        axes[0, k].imshow(st.images[k])
        axes[0, k].set_title(f"static train {st.frame_indices[k]}", fontsize=8)
    for k in range(min(n_views, len(dy))):
        axes[1, k].imshow(dy.images[k])
        axes[1, k].set_title(f"dynamic t={dy.times[k]:.2f}" if dy.times is not None else "dynamic", fontsize=8)
        if dy.masks is not None:
            overlay = dy.images[k] * 0.35 + 0.65 * np.where(dy.masks[k][..., None], [1.0, 0.1, 0.1], dy.images[k])
            axes[2, k].imshow(np.clip(overlay, 0, 1))
            axes[2, k].set_title(f"motion mask ({int(dy.masks[k].sum())} px)", fontsize=8)
    fig.suptitle(f"scenes: static {st.W}px ({static_root.name}), dynamic {dy.W}px ({dyn_root.name})", fontsize=9)
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out

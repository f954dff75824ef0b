from __future__ import annotations

import json
import math
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from nerfpipe.config.scenes import DynamicSceneConfig, StaticSceneConfig
from nerfpipe.core.params import ConfigError, build
from nerfpipe.data.loader import (
    SceneError,
    area_resize,
    file_split_for,
    load_scene,
    resize_rgba,
    resolve_scene_root,
    spread,
)

CAX = 0.6911112070083618
DNERF_SCENES = ("bouncingballs", "hellwarrior", "hook", "jumpingjacks", "lego", "mutant", "standup", "trex")


def _pose(k: int) -> list:
    m = np.eye(4)
    m[:3, 3] = [0.0, -4.0 + 0.1 * k, 0.5]
    return m.tolist()


def _write(root: Path, split: str, images: list[np.ndarray], times=None, names=None, cax=CAX) -> dict:
    (root / split).mkdir(parents=True, exist_ok=True)
    frames = []
    for k, img in enumerate(images):
        name = names[k] if names else f"r_{k}"
        iio.imwrite(root / split / f"{name}.png", img)
        fr = {"file_path": f"./{split}/{name}", "rotation": 0.1, "transform_matrix": _pose(k)}
        if times is not None:
            fr["time"] = times[k]
        frames.append(fr)
    meta = {"camera_angle_x": cax, "frames": frames}
    (root / f"transforms_{split}.json").write_text(json.dumps(meta))
    return meta


def _rgba(seed: int, h=8, w=8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, size=(h, w, 4), dtype=np.uint8)
    img[0, :, 3] = 0
    img[1, :, 3] = 255
    return img


@pytest.fixture
def scene(tmp_path):
    imgs = [_rgba(k) for k in range(3)]
    _write(tmp_path, "train", imgs, times=[0.0, 0.5, 1.0])
    _write(tmp_path, "val", [_rgba(10)], times=[0.25], names=["r_0"])
    _write(tmp_path, "test", [_rgba(20), _rgba(21)], times=[0.1, 0.9], names=["r_000", "r_001"])
    return tmp_path, imgs


def test_round_trip_composite_poses_times(scene):
    root, imgs = scene
    d = load_scene(root, "train", require_time=True)
    x = imgs[1].astype(np.float32) / 255
    assert np.allclose(d.images[1], x[..., :3] * x[..., 3:] + (1 - x[..., 3:]), atol=1e-6)
    assert np.allclose(d.alpha[1], x[..., 3])
    assert np.allclose(d.images[0][0], 1.0)                              # alpha 0 -> white
    assert np.allclose(d.poses[2], _pose(2)) and d.poses.dtype == np.float32
    assert np.allclose(d.times, [0.0, 0.5, 1.0]) and (d.H, d.W) == (8, 8)
    assert d.focal == pytest.approx(4.0 / math.tan(0.5 * CAX)) and (d.near, d.far) == (2.0, 6.0)
    black = load_scene(root, "train", white_background=False)
    assert np.allclose(black.images[1], x[..., :3] * x[..., 3:], atol=1e-6)
    t = d.as_torch()
    assert tuple(t["images"].shape) == (3, 8, 8, 3) and "times" in t


def test_each_frame_keeps_its_own_image_pose_and_time(tmp_path):
    # frames listed out of name order and out of time order, each image painted with its own time: a loader that
    # sorted files, reordered frames or paired a frame with its neighbour's image, pose or time would fail here
    names, times = ["r_10", "r_2", "r_0", "r_7"], [0.75, 0.0, 1.0, 0.25]
    (tmp_path / "train").mkdir()
    frames = []
    for k, (name, t) in enumerate(zip(names, times)):
        img = np.zeros((4, 4, 4), np.uint8)
        img[..., :3], img[..., 3] = int(round(255 * t)), 255
        iio.imwrite(tmp_path / "train" / f"{name}.png", img)
        pose = np.eye(4)
        pose[:3, 3] = [t, 2 * t + 1, -t]                      # the camera centre also encodes the time
        frames.append({"file_path": f"./train/{name}", "time": t, "transform_matrix": pose.tolist()})
    (tmp_path / "transforms_train.json").write_text(json.dumps({"camera_angle_x": CAX, "frames": frames}))
    d = load_scene(tmp_path, "train", require_time=True)
    assert [Path(f).stem for f in d.file_paths] == names
    for i in range(4):
        assert d.images[i].mean() == pytest.approx(round(255 * d.times[i]) / 255, abs=1e-6)
        assert np.allclose(d.poses[i][:3, 3], [d.times[i], 2 * d.times[i] + 1, -d.times[i]])
    picked = load_scene(tmp_path, "train", indices=[3, 1], require_time=True)
    assert picked.frame_indices == (3, 1) and [Path(f).stem for f in picked.file_paths] == ["r_7", "r_2"]
    assert picked.images[0].mean() == pytest.approx(round(255 * 0.25) / 255, abs=1e-6)


def test_frame_selection_and_test_split(scene):
    root, _ = scene
    d = load_scene(root, "train", indices=[2, 0])
    assert d.frame_indices == (2, 0) and np.allclose(d.times, [1.0, 0.0])
    assert len(load_scene(root, "train", max_frames=2)) == 2
    n = len(load_scene(root, "train"))
    ends = load_scene(root, "train", spread_frames=2)              # spread over the split: its first and last
    assert ends.frame_indices == (0, n - 1)
    assert file_split_for("test", "val") == "val" and file_split_for("test") == "test"
    assert file_split_for("train", "val") == "train"
    v = load_scene(root, "test", test_split="val")
    assert v.file_split == "val" and v.file_paths[0].endswith("val/r_0.png")
    t = load_scene(root, "test")
    assert t.file_paths[1].endswith("test/r_001.png")                    # padded names: file_path + ".png"
    with pytest.raises(SceneError, match="out of range"):
        load_scene(root, "train", indices=[3])


def test_pointer_file(scene, tmp_path_factory):
    root, _ = scene
    ptr = tmp_path_factory.mktemp("ptr") / "scenes" / "static"
    ptr.mkdir(parents=True)
    import os
    (ptr / "scene.json").write_text(json.dumps({"root": os.path.relpath(root, ptr)}))
    assert resolve_scene_root(ptr) == root.resolve()
    d = load_scene(ptr, "test", test_split="val")
    assert d.file_split == "val" and d.root == root.resolve() and d.file_paths[0] == str(root.resolve() / "val/r_0.png")
    (ptr / "scene.json").write_text(json.dumps({"root": "../nowhere"}))
    with pytest.raises(SceneError, match="nowhere.*not found"):
        load_scene(ptr, "train")


def test_resize_preserves_mean_premultiplied_colour(scene):
    root, imgs = scene
    full = load_scene(root, "train", white_background=False)
    for res in (4, 3):
        small = load_scene(root, "train", resolution=res, white_background=False)
        assert (small.H, small.W) == (res, res)
        assert small.focal == pytest.approx(full.focal * res / 8)
        # white_background=False gives rgb * a: the premultiplied colour, whose mean area averaging keeps
        assert np.allclose(small.images.mean(axis=(1, 2)), full.images.mean(axis=(1, 2)), atol=1e-5)
        assert np.allclose(small.alpha.mean(axis=(1, 2)), full.alpha.mean(axis=(1, 2)), atol=1e-5)
    # by hand: one opaque red pixel among three transparent black ones -> alpha 1/4, colour stays red
    block = np.zeros((2, 2, 4))
    block[0, 0] = [1.0, 0.0, 0.0, 1.0]
    out = resize_rgba(block, 1, 1)[0, 0]
    assert np.allclose(out, [1.0, 0.0, 0.0, 0.25])
    assert np.allclose(area_resize(np.arange(16.0).reshape(4, 4), 2, 2, channels=False), [[2.5, 4.5], [10.5, 12.5]])
    with pytest.raises(SceneError, match="exceeds the native width"):
        load_scene(root, "train", resolution=16)


def test_masks_are_loaded(scene):
    root, _ = scene
    (root / "masks" / "train").mkdir(parents=True)
    for k in range(3):
        m = np.zeros((8, 8), np.uint8)
        m[k:k + 2, :4] = 255
        iio.imwrite(root / "masks" / "train" / f"r_{k}.png", m)
    d = load_scene(root, "train")
    assert d.masks.dtype == bool and d.masks[1].sum() == 8 and d.masks[1][1, 0] and not d.masks[1][0, 0]
    assert load_scene(root, "train", resolution=4).masks[0].sum() == 2


# ---------------------------------------------------------------- bad input, clear errors before heavy work

def _edit_json(root: Path, split: str, fn) -> Path:
    p = root / f"transforms_{split}.json"
    meta = json.loads(p.read_text())
    fn(meta)
    p.write_text(json.dumps(meta))
    return p


def test_missing_folder(tmp_path):
    with pytest.raises(SceneError, match="nope: scene folder not found"):
        load_scene(tmp_path / "nope", "train")
    with pytest.raises(SceneError, match="transforms_train.json: transforms file not found"):
        load_scene(tmp_path, "train")
    with pytest.raises(SceneError, match="split must be one of"):
        load_scene(tmp_path, "training")


@pytest.mark.parametrize("edit, message", [
    (lambda m: m.pop("frames"), r"transforms_train.json: missing 'frames'"),
    (lambda m: m.pop("camera_angle_x"), r"transforms_train.json: missing 'camera_angle_x'"),
    (lambda m: m["frames"][1].pop("transform_matrix"), r"frame 1 \(./train/r_1\): missing 'transform_matrix'"),
    (lambda m: m["frames"][2].__setitem__("transform_matrix", m["frames"][2]["transform_matrix"][:3]),
     r"frame 2 \(./train/r_2\): transform_matrix must be 4x4, got shape \(3, 4\)"),
    (lambda m: m["frames"][1].__setitem__("time", 1.5), r"frame 1 \(./train/r_1\): time must be a number in \[0, 1\], got 1.5"),
    (lambda m: m["frames"][0].pop("time"), r"frame 0 has no 'time' but 2 other frames do"),
])
def test_bad_json(scene, edit, message):
    root, _ = scene
    _edit_json(root, "train", edit)
    with pytest.raises(SceneError, match=message):
        load_scene(root, "train")


def test_require_time(tmp_path):
    _write(tmp_path, "train", [_rgba(0)])
    assert load_scene(tmp_path, "train").times is None
    with pytest.raises(SceneError, match=r"frame 0 \(./train/r_0\): missing 'time' \(required"):
        load_scene(tmp_path, "train", require_time=True)


def test_missing_png_reported_before_decoding(scene):
    root, _ = scene
    (root / "train" / "r_0.png").write_bytes(b"not a png")    # decoding this would fail differently
    (root / "train" / "r_2.png").unlink()
    with pytest.raises(SceneError, match=r"frame 2: image .*train/r_2.png not found"):
        load_scene(root, "train")


def test_image_size_mismatch(tmp_path):
    _write(tmp_path, "train", [_rgba(0), _rgba(1, h=8, w=6)])
    with pytest.raises(SceneError, match=r"r_1.png: image size 6x8 \(WxH\) differs from 8x8"):
        load_scene(tmp_path, "train")


# ---------------------------------------------------------------- config

def test_scene_config_source_checked_at_config_time(tmp_path, scene):
    # a static scene may have one training view; a dynamic one needs two times to span [0, 1]
    build(StaticSceneConfig, {"n_train": 1}, "data.static")
    with pytest.raises(ConfigError, match=r"data\.dynamic\.n_train: got 1, allowed: >= 2"):
        build(DynamicSceneConfig, {"n_train": 1}, "data.dynamic")
    with pytest.raises(ConfigError, match=r"data.static.source: got '.*missing'.*not a folder"):
        build(StaticSceneConfig, {"source": str(tmp_path / "missing")}, "data.static")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match=r"data.dynamic.source: .*no transforms_train.json"):
        build(DynamicSceneConfig, {"source": str(tmp_path / "empty")}, "data.dynamic")
    with pytest.raises(ConfigError, match=r"data.static.test_split: got 'train'"):
        build(StaticSceneConfig, {"test_split": "train"}, "data.static")


def test_make_scene_pointer_for_real_source(scene, tmp_path_factory):
    from nerfpipe.scenes.make import make_scene
    root, _ = scene
    out = tmp_path_factory.mktemp("out") / "dynamic"
    cfg = build(DynamicSceneConfig, {"source": str(root), "test_split": "val", "resolution": 8}, "data.dynamic")
    summary = make_scene(cfg, out, dynamic=True, progress=False)
    assert summary["counts"] == {"train": 3, "val": 1, "test": 2}
    assert sorted(p.name for p in out.iterdir()) == ["scene.json", "scene_info.json"]   # no copied images
    import os
    assert json.loads((out / "scene.json").read_text()) == {"root": os.path.relpath(root.resolve(), out.resolve())}
    assert load_scene(out, "test", test_split="val").file_split == "val"
    # the test split is checked but not written: choosing another leaves the folder (and training) unchanged
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    make_scene(build(DynamicSceneConfig, {"source": str(root), "test_split": "test", "resolution": 8}, "data.dynamic"),
               out, dynamic=True, progress=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


# ---------------------------------------------------------------- real data (read only JSON + a few images)

@pytest.mark.realdata
def test_real_nerf_synthetic_lego(shared_datasets):
    root = shared_datasets / "nerf_synthetic" / "lego"
    counts = {s: len(json.loads((root / f"transforms_{s}.json").read_text())["frames"]) for s in ("train", "val", "test")}
    assert counts == {"train": 100, "val": 100, "test": 200}
    d = load_scene(root, "train", resolution=50, indices=[0, 37])
    assert d.images.shape == (2, 50, 50, 3) and d.times is None
    assert d.focal == pytest.approx(555.5556 / 8, rel=1e-5)
    assert 0.05 < d.alpha.mean() < 0.6 and d.images.max() <= 1.0
    import torch

    from nerfpipe.data.loader import read_transforms
    from nerfpipe.nerf.cameras import get_rays
    poses = read_transforms(root / "transforms_test.json")["poses"]
    assert np.allclose(np.linalg.norm(poses[:, :3, 3], axis=1), 4.0311, atol=1e-3)
    for p in poses[::25]:
        o, dr = get_rays(8, 8, 10.0, torch.tensor(p))
        oc, dc = o[4, 4], dr[4, 4]
        s = -(oc @ dc) / (dc @ dc)
        assert torch.linalg.norm(oc + s * dc) < 1e-3                      # measured: < 1e-5


@pytest.mark.realdata
@pytest.mark.parametrize("name", DNERF_SCENES)
def test_real_dnerf_times(shared_datasets, name):
    from nerfpipe.data.loader import read_transforms
    root = shared_datasets / "dnerf" / name
    for split in ("train", "val", "test"):
        t = read_transforms(root / f"transforms_{split}.json", require_time=True)["times"]
        assert t.min() >= 0.0 and t.max() <= 1.0 and np.all(np.diff(t) >= 0)
        assert t[0] == 0.0 and t[-1] == 1.0


@pytest.mark.realdata
def test_real_dnerf_lego_quirks(shared_datasets):
    root = shared_datasets / "dnerf" / "lego"
    val_as_test = load_scene(root, "test", test_split="val", resolution=40, indices=[0, 10], require_time=True)
    assert val_as_test.file_paths[1].endswith("val/r_10.png") and val_as_test.times[1] == 1.0
    padded = load_scene(root, "test", resolution=40, max_frames=1)
    assert padded.file_paths[0].endswith("test/r_000.png") and padded.images.shape == (1, 40, 40, 3)


# ---------------------------------------------------------------- what images are accepted, what is refused

def test_grey_grey_alpha_and_16_bit_images_are_read_correctly(tmp_path):
    grey = np.full((4, 4), 128, np.uint8)
    grey_alpha = np.stack([np.full((4, 4), 64, np.uint8), np.full((4, 4), 255, np.uint8)], axis=-1)
    deep = np.full((4, 4), 65535 // 4, np.uint16)        # 16-bit grey (PIL writes no 16-bit colour PNG)
    _write(tmp_path, "train", [grey, grey_alpha, deep])
    d = load_scene(tmp_path, "train")
    assert np.allclose(d.images[0], 128 / 255) and np.allclose(d.alpha[0], 1.0)
    assert np.allclose(d.images[1], 64 / 255) and np.allclose(d.alpha[1], 1.0)
    assert np.allclose(d.images[2], (65535 // 4) / 65535, atol=1e-6)          # 16-bit scaled by 65535, not 255


def test_a_pose_that_is_not_invertible_and_a_file_that_is_not_an_image(scene):
    root, _ = scene
    _edit_json(root, "train", lambda m: m["frames"][1].__setitem__("transform_matrix", np.zeros((4, 4)).tolist()))
    with pytest.raises(SceneError, match=r"frame 1 \(./train/r_1\): transform_matrix is not invertible"):
        load_scene(root, "train")


def test_garbage_image_bytes_name_the_file(scene):
    root, _ = scene
    (root / "val" / "r_0.png").write_bytes(b"\x89PNG garbage")
    with pytest.raises(SceneError, match=r"val/r_0.png: not a readable image"):
        load_scene(root, "val")


def test_unparsable_json_names_the_file(scene):
    root, _ = scene
    (root / "transforms_val.json").write_text("{ not json")
    with pytest.raises(SceneError, match=r"transforms_val.json: not valid JSON"):
        load_scene(root, "val")


def test_spread_views_cover_the_split_evenly():
    """50 of lego's 200 test views (which circle the object): 0 and 199 among them, 4 or 5 apart, all distinct."""
    idx = spread(200, 50)
    assert len(set(idx)) == 50 and idx[0] == 0 and idx[-1] == 199
    assert set(np.diff(idx).tolist()) <= {4, 5}
    assert spread(11, 50) == list(range(11)) and spread(7, 1) == [0] and spread(7, 3) == [0, 3, 6]
    with pytest.raises(SceneError, match="spread_frames must be >= 1"):
        spread(7, 0)

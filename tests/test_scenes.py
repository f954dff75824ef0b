from __future__ import annotations

import json
import math

import imageio.v3 as iio
import numpy as np
import pytest

from nerfpipe.data.loader import load_scene
from nerfpipe.nerf.cameras import get_rays_np, look_at
from nerfpipe.scenes import primitives as P
from nerfpipe.scenes.scene import (
    Light,
    Material,
    Primitive,
    Scene,
    build_scene,
    motion_mask,
    primitive_ids,
    render_rgba,
)
from nerfpipe.scenes.textures import Checker, Noise, Solid, Stripes
from nerfpipe.scenes.writer import write_procedural_scene

RES = 24


@pytest.fixture(scope="module")
def static_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("static")
    write_procedural_scene(out, dynamic=False, resolution=RES, n_train=4, n_val=2, n_test=3, seed=5,
                           supersample=1, progress=False)
    return out


@pytest.fixture(scope="module")
def dynamic_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("dynamic")
    write_procedural_scene(out, dynamic=True, resolution=RES, n_train=6, n_val=2, n_test=3, seed=2,
                           supersample=2, progress=False)
    return out


def _rodrigues(v, axis, angle):
    """v cos + (k x v) sin + k (k.v)(1 - cos), written independently of the scene code."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    return v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * (k @ v) * (1 - math.cos(angle))


# ---------------------------------------------------------------- exact intersections (closed forms)

def test_sphere_box_cylinder_disc_hits_by_hand():
    o = np.array([[0.0, 0.0, -5.0]])
    t, n, _ = P.intersect_sphere(o, np.array([[0.0, 0.0, 2.0]]), 1.0)       # |d| = 2: t = 4 / 2
    assert t[0] == pytest.approx(2.0) and np.allclose(n[0], [0, 0, -1])
    t, n, _ = P.intersect_box(np.array([[5.0, 0.5, 0.5]]), np.array([[-1.0, 0.0, 0.0]]), np.array([1.0, 2.0, 3.0]))
    assert t[0] == pytest.approx(4.0) and np.allclose(n[0], [1, 0, 0])
    t, n, _ = P.intersect_cylinder(np.array([[3.0, 0.0, 0.2]]), np.array([[-1.0, 0.0, 0.0]]), 0.5, 1.0)
    assert t[0] == pytest.approx(2.5) and np.allclose(n[0], [1, 0, 0])
    t, n, _ = P.intersect_cylinder(np.array([[0.1, 0.2, 5.0]]), np.array([[0.0, 0.0, -1.0]]), 0.5, 1.0)
    assert t[0] == pytest.approx(4.0) and np.allclose(n[0], [0, 0, 1])      # top cap
    t, _, _ = P.intersect_cylinder(np.array([[0.6, 0.0, 5.0]]), np.array([[0.0, 0.0, -1.0]]), 0.5, 1.0)
    assert np.isinf(t[0])                                                   # parallel, outside the radius
    t, _, uv = P.intersect_disc(np.array([[0.3, -0.2, 2.0], [2.0, 0.0, 2.0]]), np.array([[0, 0, -1.0]] * 2), 1.0)
    assert t[0] == pytest.approx(2.0) and np.allclose(uv[0], [0.3, -0.2]) and np.isinf(t[1])


def test_oriented_box_in_scene():
    # unit cube rotated 45 deg about z: a ray along -x from (5, 0, 0) meets the vertical edge at x = sqrt(2)
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    scene = Scene([Primitive("b", "box", (1.0, 1.0, 1.0), R, np.zeros(3), Material(Solid((1, 1, 1))))])
    hit = scene.intersect(np.array([[5.0, 0.0, 0.3], [5.0, 3.0, 0.0]]), np.array([[-1.0, 0, 0]] * 2))
    assert hit.t[0] == pytest.approx(5 - math.sqrt(2)) and hit.prim[0] == 0
    assert hit.prim[1] == -1 and np.isinf(hit.t[1])


# ---------------------------------------------------------------- textures and analytic pixel colour

def test_textures_closed_form():
    c0, c1 = (0.1, 0.2, 0.3), (0.9, 0.8, 0.7)
    uv = np.array([[0.05, 0.05], [0.15, 0.05], [-0.05, 0.05], [0.15, 0.15]])
    out = Checker(c0, c1, 0.1)(uv)
    assert np.allclose(out, [c0, c1, c1, c0])
    out = Stripes(c0, c1, 0.2, axis=1)(np.array([[5.0, 0.05], [5.0, 0.15], [-3.0, 0.25]]))
    assert np.allclose(out, [c0, c1, c0])
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 40), np.linspace(0, 1, 40)), -1).reshape(-1, 2)
    n = Noise((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))(grid)
    assert n.min() >= 0 and n.max() <= 1 and n.std() > 0.03                  # varies, stays in range
    assert np.array_equal(n, Noise((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))(grid))   # deterministic


def test_rendered_pixel_equals_analytic_texture_and_shading():
    # camera straight down from (0, 0, 4) (identity rotation looks down -z) onto the top (z = 0.5) of a box
    size, c0, c1 = 0.15, (0.9, 0.1, 0.1), (0.1, 0.2, 0.9)
    L = np.array([0.3, -0.2, 0.9]) / np.linalg.norm([0.3, -0.2, 0.9])
    ks, shin, amb, inten = 0.5, 20.0, 0.2, 0.7
    scene = Scene([Primitive("top", "box", (1.0, 1.0, 0.5), np.eye(3), np.zeros(3),
                             Material(Checker(c0, c1, size), ks=ks, shininess=shin))],
                  lights=(Light(tuple(L), inten),), ambient=amb)
    H = W = 16
    f = 40.0
    c2w = np.eye(4)
    c2w[2, 3] = 4.0
    img = render_rgba(scene, H, W, f, c2w, supersample=1)
    checked = 0
    for j, i in [(0, 0), (3, 11), (7, 9), (12, 5), (15, 15)]:
        d = np.array([(i - W / 2) / f, -(j - H / 2) / f, -1.0])
        p = np.array([0, 0, 4.0]) + 3.5 * d                    # the plane z = 0.5 is 3.5 below the camera
        assert abs(p[0]) < 1 and abs(p[1]) < 1
        parity = (math.floor(p[0] / size) + math.floor(p[1] / size)) % 2
        albedo = np.array(c1 if parity else c0)
        n = np.array([0, 0, 1.0])
        v = -d / np.linalg.norm(d)
        h = (v + L) / np.linalg.norm(v + L)
        expect = np.clip(albedo * (amb + inten * max(n @ L, 0)) + ks * inten * max(n @ h, 0) ** shin, 0, 1)
        assert np.allclose(img[j, i, :3], expect, atol=1e-9), (i, j)
        assert img[j, i, 3] == 1.0
        checked += 1
    assert checked == 5


def test_specular_depends_on_view_lambert_does_not():
    L = (0.0, 0.0, 1.0)
    for ks, should_differ in [(0.8, True), (0.0, False)]:
        scene = Scene([Primitive("s", "disc", (5.0,), np.eye(3), np.zeros(3), Material(Solid((0.5, 0.5, 0.5)), ks, 10))],
                      lights=(Light(L, 0.6),), ambient=0.1)
        target = np.zeros((1, 3))
        cols = []
        for eye in [(0.0, 0.0, 3.0), (2.5, 0.0, 1.0)]:     # the same surface point seen from two directions
            eye = np.array([eye])
            hit = scene.intersect(eye, target - eye)
            cols.append(scene.shade(hit, target - eye)[0])
        assert (not np.allclose(cols[0], cols[1])) == should_differ


def test_supersampled_alpha_is_fractional_at_silhouettes():
    scene = build_scene(dynamic=False)
    img = render_rgba(scene, 20, 20, 24.0, look_at((3.0, -2.0, 1.5)), supersample=2)
    a = img[..., 3]
    assert set(np.unique(np.round(a * 4)).tolist()) <= {0, 1, 2, 3, 4}
    assert ((a > 0) & (a < 1)).any() and (a == 0).any() and (a == 1).any()
    assert np.all(img[..., :3][a == 0] == 0)


# ---------------------------------------------------------------- the default scenes and their cameras

def test_scene_fits_near_far_from_radius_4():
    for dynamic in (False, True):
        scene = build_scene(dynamic)
        for t in np.linspace(0, 1, 9):
            assert scene.extent(t) <= 1.5
    scene = build_scene(True)
    for eye in [(4.0, 0.0, 0.0), (0.0, 2.0, 3.4641), (-2.8, -2.8, 0.2)]:
        o, d = get_rays_np(16, 16, 20.0, look_at(eye))
        hit = scene.intersect(o, d, 0.3)
        ts = hit.t[hit.prim >= 0] * np.linalg.norm(d.reshape(-1, 3)[hit.prim >= 0], axis=1)
        assert ts.size > 0 and ts.min() > 2.0 and ts.max() < 6.0


def test_static_layout_and_cameras(static_dir):
    for split, n in [("train", 4), ("val", 2), ("test", 3)]:
        meta = json.loads((static_dir / f"transforms_{split}.json").read_text())
        assert meta["camera_angle_x"] == pytest.approx(0.6911112, abs=1e-6)
        assert len(meta["frames"]) == n
        for k, fr in enumerate(meta["frames"]):
            assert fr["file_path"] == f"./{split}/r_{k}" and "rotation" in fr and "time" not in fr
            img = iio.imread(static_dir / split / f"r_{k}.png")
            assert img.shape == (RES, RES, 4) and img.dtype == np.uint8
            m = np.array(fr["transform_matrix"])
            assert m.shape == (4, 4) and np.allclose(m[3], [0, 0, 0, 1])
            R, c = m[:3, :3], m[:3, 3]
            assert np.linalg.norm(c) == pytest.approx(4.0) and c[2] > 0        # upper hemisphere, radius 4
            assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) == pytest.approx(1.0)
            assert np.allclose(np.cross(c, -R[:, 2]), 0, atol=1e-9) and c @ -R[:, 2] < 0  # looks at origin
            assert abs(R[2, 0]) < 1e-9                                           # camera x horizontal (up = +z)
            assert img[..., 3].max() == 255 and img[..., 3].min() == 0          # object and background
    test_meta = json.loads((static_dir / "transforms_test.json").read_text())
    zs = [fr["transform_matrix"][2][3] for fr in test_meta["frames"]]
    assert np.allclose(zs, 4 * math.sin(math.radians(30)))                     # a circle at 30 deg


def test_static_round_trip_through_loader(static_dir):
    d = load_scene(static_dir, "train")
    assert d.images.shape == (4, RES, RES, 3) and d.times is None and d.masks is None
    png = iio.imread(static_dir / "train" / "r_2.png").astype(np.float32) / 255
    expect = png[..., :3] * png[..., 3:] + (1 - png[..., 3:])
    assert np.allclose(d.images[2], expect, atol=1e-6)
    meta = json.loads((static_dir / "transforms_train.json").read_text())
    assert np.allclose(d.poses, np.array([fr["transform_matrix"] for fr in meta["frames"]]), atol=1e-6)
    assert d.focal == pytest.approx(0.5 * RES / math.tan(0.5 * 0.6911112070083618))
    # the rendered pixel (supersample 1) equals a fresh render of the same camera
    scene = build_scene(False)
    rgba = render_rgba(scene, RES, RES, d.focal, meta["frames"][2]["transform_matrix"], supersample=1)
    assert np.abs(np.round(rgba * 255) / 255 - png).max() < 1e-6


def test_dynamic_times_and_motion_record(dynamic_dir):
    train = json.loads((dynamic_dir / "transforms_train.json").read_text())
    times = [fr["time"] for fr in train["frames"]]
    assert times[0] == 0.0 and times[-1] == 1.0 and all(a < b for a, b in zip(times, times[1:]))
    for split in ("val", "test"):
        held = [fr["time"] for fr in json.loads((dynamic_dir / f"transforms_{split}.json").read_text())["frames"]]
        assert all(0 <= t <= 1 for t in held) and not set(held) & set(times)
    rec = json.loads((dynamic_dir / "motion.json").read_text())
    for split in ("train", "test"):
        frames = json.loads((dynamic_dir / f"transforms_{split}.json").read_text())["frames"]
        for fr, ang in zip(frames, rec["frame_angles"][split]):
            assert ang == pytest.approx(rec["rest"] + rec["amplitude"] * math.sin(2 * math.pi * rec["cycles"] * fr["time"]))
    # the renderer's part pose at time t equals the recorded hinge motion applied to the static (t = 0) pose
    dyn, stat = build_scene(True), build_scene(False)
    names = [p.name for p in dyn.primitives]
    assert rec["moving_primitives"] == [names[k] for k in rec["moving_ids"]] and "shovel" in rec["moving_primitives"]
    k = names.index("shovel")
    hinge = np.array(rec["hinge_point"])
    for t in (0.2, 0.7):
        ang = rec["rest"] + rec["amplitude"] * math.sin(2 * math.pi * rec["cycles"] * t)
        p0 = stat.primitives[k].position                                     # at angle(0) = rest
        expect = hinge + _rodrigues(p0 - hinge, rec["axis"], ang - rec["rest"])
        assert np.allclose(dyn.pose(k, t)[1], expect, atol=1e-9)
    assert np.allclose(dyn.pose(names.index("body"), 0.7)[1], stat.primitives[names.index("body")].position)


def test_motion_masks(dynamic_dir):
    rec = json.loads((dynamic_dir / "motion.json").read_text())
    scene = build_scene(True)
    d = load_scene(dynamic_dir, "train", require_time=True)
    assert d.masks is not None and d.masks.shape == (6, RES, RES) and d.masks.dtype == bool
    assert d.masks.any(axis=(1, 2)).sum() >= 4                         # the arm is seen in most views
    assert not (d.masks & (d.alpha == 0)).any()                         # only on the object
    for n in range(len(d)):
        ids = primitive_ids(scene, RES, RES, d.focal, d.poses[n].astype(np.float64), float(d.times[n]))
        assert np.array_equal(d.masks[n], np.isin(ids, rec["moving_ids"]))  # exactly the moving part
        raw = iio.imread(dynamic_dir / "masks" / "train" / f"r_{n}.png")
        assert raw.dtype == np.uint8 and set(np.unique(raw).tolist()) <= {0, 255}
    # independently: a camera aimed at the shovel's centre (own Rodrigues) sees a moving part at its centre
    hinge = np.array(rec["hinge_point"])
    stat = build_scene(False)
    p0 = stat.primitives[[p.name for p in stat.primitives].index("shovel")].position
    masks = []
    for t in (0.0, 0.25, 0.75):
        ang = rec["amplitude"] * math.sin(2 * math.pi * rec["cycles"] * t)
        c = hinge + _rodrigues(p0 - hinge, rec["axis"], ang)
        out = np.array([c[0], c[1], 0.0]) / np.linalg.norm(c[:2]) + np.array([0, 0, 0.6])
        cam = look_at(c + 2.5 * out / np.linalg.norm(out), c)
        m = motion_mask(scene, 16, 16, 20.0, cam, t)
        assert m[8, 8]
        # a static part (the red dome) from above is never masked
        dome = look_at((0.3, 0.2, 4.0), stat.primitives[[p.name for p in stat.primitives].index("dome")].position)
        assert not motion_mask(scene, 16, 16, 60.0, dome, t)[8, 8]
        masks.append(motion_mask(scene, 32, 32, 40.0, look_at((3.0, -2.5, 1.5)), t))
    assert not np.array_equal(masks[1], masks[2]) and masks[1].any() and masks[2].any()   # changes with time


def test_stages_end_to_end_tiny(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path
    repo = Path(__file__).resolve().parents[1]
    import yaml
    full = yaml.safe_load((repo / "params.yaml").read_text())["data"]
    for key in ("static", "dynamic"):
        full[key].update(resolution=12, n_train=3, n_val=1, n_test=2, supersample=1)
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"data": full}))
    env = {**os.environ, "PYTHONPATH": str(repo)}       # the stages of this checkout, run in a workspace of their own
    run = lambda *a: subprocess.run([sys.executable, "-m", *a, "--params", str(params)], cwd=tmp_path, check=True,
                                    capture_output=True, text=True, env=env)
    run("stages.make_scene", "--group", "static")
    run("stages.make_scene", "--group", "dynamic")
    run("stages.scenes_figure")
    fig = iio.imread(tmp_path / "reports/figures/scenes.png")
    assert fig.shape[0] > 100 and fig.shape[1] > 200 and fig[..., :3].std() > 10   # drawn, not blank
    assert load_scene(tmp_path / "data/scenes/dynamic", "test").times.shape == (2,)
    counts = json.loads((tmp_path / "data/scenes/static/scene_info.json").read_text())["counts"]
    assert counts == {"train": 3, "val": 1, "test": 2}


@pytest.mark.parametrize("dynamic", [False, True])
def test_rendering_a_scene_again_gives_the_same_bytes(tmp_path, dynamic):
    # other stages depend on the scene folder: a rerun with the same params must not change its hash
    kw = dict(dynamic=dynamic, resolution=12, n_train=3, n_val=1, n_test=2, seed=4, supersample=2, progress=False)
    summary = write_procedural_scene(tmp_path / "a", **kw)
    write_procedural_scene(tmp_path / "b", **kw)
    files = lambda root: {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}
    assert files(tmp_path / "a") == files(tmp_path / "b")
    assert "render_seconds" in summary                        # timings are returned and printed, not written
    assert "render_seconds" not in json.loads((tmp_path / "a" / "scene_info.json").read_text())


def test_the_ramp_raises_the_arm_steadily_and_the_sine_brings_it_back():
    ramp = build_scene(dynamic=True, profile="ramp", amplitude_deg=40.0).motions["arm"]
    sine = build_scene(dynamic=True, profile="sine", amplitude_deg=40.0).motions["arm"]
    rest = math.radians(25.0)
    assert ramp.angle(0.0) == pytest.approx(rest) and ramp.angle(0.5) == pytest.approx(rest + math.radians(20.0))
    assert ramp.angle(1.0) == pytest.approx(rest + math.radians(40.0))
    # one cycle of the sine: the top at t = 1/4, back at rest at t = 1/2
    assert sine.angle(0.25) == pytest.approx(rest + math.radians(40.0)) and sine.angle(0.5) == pytest.approx(rest)
    assert "rest + amplitude * t" in ramp.record()["angle_formula"]


def test_the_bucket_arm_is_larger_than_the_thin_one_and_an_unknown_arm_is_refused():
    def shovel_volume(scene):
        (prim,) = [p for p in scene.primitives if p.name == "shovel"]
        return float(np.prod(prim.size))
    thin, bucket = build_scene(dynamic=True, arm="thin"), build_scene(dynamic=True, arm="bucket")
    # half-sizes 0.08 x 0.15 x 0.07 against 0.13 x 0.2 x 0.12: 2.2x the volume
    assert shovel_volume(bucket) / shovel_volume(thin) == pytest.approx(0.13 * 0.2 * 0.12 / (0.08 * 0.15 * 0.07))
    with pytest.raises(ValueError, match="arm: 'huge'; allowed: thin, bucket"):
        build_scene(arm="huge")

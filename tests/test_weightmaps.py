"""Weight maps: block MSE by hand on an image whose size is not a multiple of the patch, the power and
normalisation, the delta map of a zero and of a rigid deformation, thresholds and mask scores; config errors."""
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from nerfpipe.config.finetune import DeltaMapConfig, MSEMapConfig, ThresholdConfig, eval_steps
from nerfpipe.core.params import ConfigError, build, load_list
from nerfpipe.data.loader import SceneData
from nerfpipe.guided.weightmaps import block_mean, delta_map, mask_scores, mse_weights, threshold_value
from nerfpipe.nerf.pixel_samplers import DeltaKnobs


def test_block_mean_by_hand_with_edge_blocks_kept():
    # 5 x 7 with 3 x 3 blocks: rows {0,1,2}, {3,4}; columns {0,1,2}, {3,4,5}, {6}
    x = np.arange(35, dtype=np.float64).reshape(5, 7)
    out = block_mean(x, 3)
    assert out.shape == (5, 7)
    assert out[0, 0] == pytest.approx(np.mean([0, 1, 2, 7, 8, 9, 14, 15, 16]))
    assert out[2, 5] == pytest.approx(np.mean([3, 4, 5, 10, 11, 12, 17, 18, 19]))
    assert out[1, 6] == pytest.approx(np.mean([6, 13, 20]))               # a 3 x 1 edge block
    assert out[4, 0] == pytest.approx(np.mean([21, 22, 23, 28, 29, 30]))  # a 2 x 3 edge block
    assert out[3, 6] == pytest.approx(np.mean([27, 34]))                  # the 2 x 1 corner block
    assert len(np.unique(out)) == 6                                       # one value per block
    with pytest.raises(ValueError, match="patch must be >= 1"):
        block_mean(x, 0)


def test_mse_weights_are_block_mse_to_the_power_normalised():
    gt = np.zeros((1, 4, 4, 3))
    renders = np.zeros((1, 4, 4, 3))
    renders[0, :2, :2] = 0.2          # block (0, 0): squared error 0.04
    renders[0, 2:, 2:] = 0.4          # block (1, 1): 0.16, four times worse
    w, stats = mse_weights(renders, gt, 2, 0.5)
    w = w.reshape(4, 4)
    assert w.sum() == pytest.approx(1.0)
    assert w[2, 2] / w[0, 0] == pytest.approx(4 ** 0.5)                   # N times worse -> N^0.5 as likely
    assert w[0, 3] == 0 and w[3, 0] == 0                                  # perfect blocks are never drawn
    assert stats["max_block_mse"] == pytest.approx(0.16)
    uniform, _ = mse_weights(renders, gt, 2, 0.0)                         # exponent 0: every pixel alike
    assert np.allclose(uniform, 1 / 16)
    perfect, _ = mse_weights(gt, gt, 2, 0.4)
    assert not perfect.any()                                             # all zero: the sampler falls back


def _line_scene(n_frames=2, h=3, w=4, times=(0.0, 0.5)) -> SceneData:
    """Cameras 4 units from the origin looking at it, as in the Blender scenes (near 2, far 6)."""
    poses = np.tile(np.eye(4, dtype=np.float32), (n_frames, 1, 1))
    poses[:, 2, 3] = 4.0                              # camera at z = 4 looking down -z
    return SceneData(images=np.zeros((n_frames, h, w, 3), np.float32), alpha=np.zeros((n_frames, h, w), np.float32),
                     poses=poses, focal=2.0, H=h, W=w, times=np.asarray(times, np.float32), masks=None,
                     file_paths=("a",) * n_frames, frame_indices=tuple(range(n_frames)), split="train",
                     file_split="train", root=Path("."), camera_angle_x=1.0,
                     white_background=True)


def test_delta_map_of_zero_and_of_a_rigid_shift():
    data = _line_scene()
    zero = delta_map(lambda x, t: torch.zeros_like(x), data, 16, torch.device("cpu"))
    assert zero.shape == (2 * 3 * 4,) and not zero.any()
    shift = torch.tensor([0.1, -0.2, 0.05])
    rigid = delta_map(lambda x, t: shift.expand_as(x), data, 16, torch.device("cpu"))
    assert np.allclose(rigid, 16 * 0.35)                                  # n_samples x |dx|_1, every ray
    # the time reaches the deformation: dx = t (1, 1, 1) sums to n * 3 t
    timed = delta_map(lambda x, t: t.expand(-1, 3), data, 8, torch.device("cpu")).reshape(2, -1)
    assert np.allclose(timed[0], 0.0) and np.allclose(timed[1], 8 * 3 * 0.5)
    # over the scene box [-1, 1]^3 only. Ray (column i, row j) has direction ((i - 2) / 2, -(j - 1.5) / 2, -1) from
    # z = 4: it enters the box at t = 3 only if both slopes are <= 1/3, i.e. column 2 and rows 1, 2. All 16
    # midpoints of its chord lie in the box; the other rays miss it and sum to 0.
    boxed = delta_map(lambda x, t: shift.expand_as(x), data, 16, torch.device("cpu"), bound=1.0).reshape(2, 3, 4)
    expected = np.zeros((3, 4))
    expected[1, 2] = expected[2, 2] = 16 * 0.35
    assert np.allclose(boxed[0], expected) and np.allclose(boxed[1], expected)


def test_thresholds_and_mask_scores():
    values = np.concatenate([np.full(90, 0.1), np.full(10, 5.0)])
    assert 0.1 < threshold_value(values, "otsu", 0.0) < 5.0
    assert threshold_value(values, "quantile", 0.5) == pytest.approx(0.1)
    assert threshold_value(values, "absolute", 2.0) == 2.0
    assert threshold_value(np.zeros(5), "otsu", 0.0) == 0.0                # one value: nothing above it
    with pytest.raises(ValueError, match=r"quantile threshold must lie in \(0, 1\)"):
        threshold_value(values, "quantile", 1.0)
    truth = np.array([1, 1, 1, 0, 0, 0, 0, 0], bool)
    mask = np.array([1, 1, 0, 1, 0, 0, 0, 0], bool)
    s = mask_scores(mask, truth)
    assert (s["iou"], s["precision"], s["recall"]) == pytest.approx((2 / 4, 2 / 3, 2 / 3))


def test_sampler_and_map_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"finetune\.delta\.mix: got 1\.5, allowed: >= 0\.0 and <= 1\.0"):
        build(DeltaKnobs, {"mix": 1.5}, "finetune.delta")
    with pytest.raises(ConfigError, match=r"weightmaps\.mse\.exponent: got -0\.4, allowed: >= 0\.0"):
        build(MSEMapConfig, {"exponent": -0.4}, "weightmaps.mse")
    with pytest.raises(ConfigError, match=r"weightmaps\.mse\.exponent: got nan, expected a finite number"):
        build(MSEMapConfig, {"exponent": float("nan")}, "weightmaps.mse")
    with pytest.raises(ConfigError, match=r"weightmaps\.mse\.patch: got 0, allowed: >= 1"):
        build(MSEMapConfig, {"patch": 0}, "weightmaps.mse")
    with pytest.raises(ConfigError, match=r"weightmaps\.delta\.threshold\.value: got 1\.2, a quantile must lie"):
        build(DeltaMapConfig, {"threshold": {"method": "quantile", "value": 1.2}}, "weightmaps.delta")
    with pytest.raises(ConfigError, match=r"weightmaps\.delta\.threshold\.method: got 'mean', allowed: 'otsu'"):
        build(ThresholdConfig, {"method": "mean"}, "weightmaps.delta.threshold")
    with pytest.raises(ConfigError, match=r"finetune\.eval_at: \[2\.0, 1\.5\] is not strictly increasing"):
        eval_steps(load_list("finetune.eval_at", {"finetune": {"eval_at": [2.0, 1.5]}}, float), 100)
    with pytest.raises(ConfigError, match=r"finetune\.eval_at: \[1\.0, 2\.0\]: every entry must exceed 1\.0"):
        eval_steps((1.0, 2.0), 100)
    assert eval_steps((2.0, 2.8, 3.8), 50_000) == (100_000, 140_000, 190_000)   # the report's schedule


# ---------------------------------------------------------------------------------------------- mask variants
def _box_scene(times=(0.25, 0.5, 0.75, 1.0), h=16, w=16) -> SceneData:
    """A camera 4 units above the origin looking down -z at every frame (pixels 0.1 apart at z = 0)."""
    import dataclasses
    return dataclasses.replace(_line_scene(len(times), h, w, times), focal=40.0)


def _box(t, centre=None):
    """The box of half-size 0.3 around (c, 0, 0) at time t: c = 0.3 t, or ``centre(t)``."""
    c = 0.3 * t if centre is None else centre(t)
    return lambda x: ((x[:, 0] - c).abs() < 0.3) & (x[:, 1].abs() < 0.3) & (x[:, 2].abs() < 0.3)


def _truth(data, centre=None) -> np.ndarray:
    """The pixels whose ray crosses the box at the frame's time: points every 1 mm along each camera ray."""
    from nerfpipe.nerf.cameras import get_rays
    depths = torch.linspace(3.0, 5.0, 2001)
    out = []
    for t, pose in zip(data.times, data.poses):
        o, d = get_rays(data.H, data.W, data.focal, torch.from_numpy(pose))
        x = o.reshape(-1, 1, 3) + depths[None, :, None] * d.reshape(-1, 1, 3)
        out.append(_box(float(t), centre)(x.reshape(-1, 3)).reshape(-1, len(depths)).any(dim=1).numpy())
    return np.stack(out)


def _variant(name):
    from nerfpipe.config.finetune import MASK_VARIANTS
    return MASK_VARIANTS[name]


@pytest.mark.parametrize("name", ["render", "render_after_t0", "render_per_frame"])
def test_a_rigidly_moving_box_is_its_own_mask(name):
    from nerfpipe.guided.weightmaps import variant_mask
    data = _box_scene()
    centre = lambda t: 0.3 if t < 0.6 else -0.3          # at 0 at t = 0, then 0.3 to one side or the other
    # dx at time t maps a point of the moved box back to where it was at t = 0, 0 elsewhere; density only in the box
    deformation = lambda x, t: torch.where(_box(float(t[0]), centre)(x)[:, None],
                                           torch.tensor([-centre(float(t[0])), 0.0, 0.0]), 0.0)
    density = lambda x, t: _box(float(t[0]), centre)(x).float() * 50.0
    values = delta_map(deformation, data, 64, torch.device("cpu"), density=density).reshape(len(data), -1)
    mask, _ = variant_mask(values, data.times, _variant(name), "otsu", 0.0)
    truth = _truth(data, centre)
    assert truth.any() and mask_scores(mask, truth)["iou"] == 1.0


def test_a_deformation_of_empty_space_gives_no_mask_under_render_weighting():
    from nerfpipe.guided.weightmaps import variant_mask
    data = _box_scene(times=(0.0, 0.5, 1.0))
    static_box = _box(0.0)
    # dx only where nothing is (the empty space around a static box), as an unconstrained D-NeRF can learn
    deformation = lambda x, t: torch.where(static_box(x)[:, None], 0.0, torch.ones(1, 3) * t)
    density = lambda x, t: static_box(x).float() * 50.0
    weighted = delta_map(deformation, data, 64, torch.device("cpu"), density=density).reshape(len(data), -1)
    mask, _ = variant_mask(weighted, data.times, _variant("render_after_t0"), "otsu", 0.0)
    assert not mask.any()
    plain = delta_map(deformation, data, 64, torch.device("cpu")).reshape(len(data), -1)
    report, _ = variant_mask(plain, data.times, _variant("report"), "otsu", 0.0)
    # the report's plain sum marks every ray of every frame after t = 0: Otsu splits frame 0 from the rest
    assert report[1:].all() and not report[0].any()


OCCUPANCY_VARIANTS = ["occupancy", "occupancy_on_hits", "occupancy_above_floor"]


def _two_boxes(t):
    """A static box around (0, -0.4, 0) and a moving one around (c, 0.4, 0), c = 0.3 before t = 0.6 and -0.3 after
    (half-size 0.2): point predicates for each, and c."""
    c = 0.3 if t < 0.6 else -0.3
    inside = lambda x, cx, cy: ((x[:, 0] - cx).abs() < 0.2) & ((x[:, 1] - cy).abs() < 0.2) & (x[:, 2].abs() < 0.2)
    return (lambda x: inside(x, 0.0, -0.4)), (lambda x: inside(x, c, 0.4)), c


def _truth_of(data, region) -> np.ndarray:
    """The pixels whose ray crosses ``region(t)`` (a point predicate) at the frame's time (points 1 mm apart)."""
    from nerfpipe.nerf.cameras import get_rays
    depths = torch.linspace(3.0, 5.0, 2001)
    out = []
    for t, pose in zip(data.times, data.poses):
        o, d = get_rays(data.H, data.W, data.focal, torch.from_numpy(pose))
        x = o.reshape(-1, 1, 3) + depths[None, :, None] * d.reshape(-1, 1, 3)
        out.append(region(float(t))(x.reshape(-1, 3)).reshape(-1, len(depths)).any(dim=1).numpy())
    return np.stack(out)


def _occupancy_maps(data, density):
    from nerfpipe.guided.weightmaps import occupancy_maps
    maps = occupancy_maps(density, data, 64, torch.device("cpu"), times=np.linspace(0.0, 1.0, 6), spacing=4.0 / 64)
    return maps["occupancy"].reshape(len(data), -1), maps["opacity"].reshape(len(data), -1)


def test_the_occupancy_change_by_hand():
    from nerfpipe.guided.weightmaps import occupancy_change
    # sigma = 10 t, spacing 0.1: alpha(s) = 1 - exp(-s); at t = 0.5 against s = 0 and 1:
    # (alpha(0.5) + alpha(1) - alpha(0.5)) / 2 = (1 - exp(-1)) / 2
    change = occupancy_change(lambda x, t: 10.0 * t[:, 0], np.array([0.0, 1.0]), spacing=0.1)
    got = change(torch.zeros(3, 3), torch.full((3, 1), 0.5))
    assert got.shape == (3,) and torch.allclose(got, torch.full((3,), (1 - math.exp(-1)) / 2))
    with pytest.raises(ValueError, match="at least 2 times"):
        occupancy_change(lambda x, t: x[:, 0], np.array([0.5]), spacing=0.1)
    with pytest.raises(ValueError, match="spacing > 0"):
        occupancy_change(lambda x, t: x[:, 0], np.array([0.0, 1.0]), spacing=0.0)


def test_the_opacity_map_is_one_through_matter_and_zero_past_it():
    data = _box_scene(times=(0.0,))
    box = _box(0.0)
    _, opacity = _occupancy_maps(data, lambda x, t: box(x).float() * 50.0)
    truth = _truth(data)
    # the rays crossing the box's 0.6 of matter keep exp(-50 * 0.6) of the light: opacity 1 to 1e-13
    assert np.allclose(opacity[truth], 1.0) and np.all(opacity[~truth] == 0.0)


@pytest.mark.parametrize("name", OCCUPANCY_VARIANTS)
def test_a_box_moving_beside_a_static_one_is_the_occupancy_mask(name):
    from nerfpipe.guided.weightmaps import variant_mask
    data = _box_scene()                          # times 0.25 ... 1: the moving box jumps at t = 0.6

    def density(x, t):
        static, moving, _ = _two_boxes(float(t[0]))
        return (static(x) | moving(x)).float() * 50.0
    change, opacity = _occupancy_maps(data, density)
    mask, _ = variant_mask(change, data.times, _variant(name), "otsu", 0.0, opacity=opacity)
    truth = _truth_of(data, lambda t: _two_boxes(t)[1])
    assert truth.any() and _truth_of(data, lambda t: _two_boxes(t)[0]).any()
    assert mask_scores(mask, truth)["iou"] == 1.0


def test_the_occupancy_change_marks_a_part_at_its_canonical_pose_where_dx_cannot():
    from nerfpipe.guided.weightmaps import variant_mask
    data = _box_scene()

    def deformation(x, t):       # canonical = the early pose: dx = 0 before t = 0.6, the box's jump back after
        _, moving, c = _two_boxes(float(t[0]))
        return torch.where(moving(x)[:, None], torch.tensor([0.3 - c, 0.0, 0.0]), 0.0)

    def density(x, t):
        static, moving, _ = _two_boxes(float(t[0]))
        return (static(x) | moving(x)).float() * 50.0
    truth = _truth_of(data, lambda t: _two_boxes(t)[1])
    dx = delta_map(deformation, data, 64, torch.device("cpu"), density=density).reshape(len(data), -1)
    by_dx, _ = variant_mask(dx, data.times, _variant("render"), "otsu", 0.0)
    change, opacity = _occupancy_maps(data, density)
    by_change, _ = variant_mask(change, data.times, _variant("occupancy_above_floor"), "otsu", 0.0, opacity=opacity)
    early = data.times < 0.6
    assert truth[early].any() and not by_dx[early].any()      # |dx| = 0 where the part is at its canonical pose
    assert mask_scores(by_change, truth)["iou"] == 1.0


def test_a_static_scene_gives_no_occupancy_mask():
    from nerfpipe.guided.weightmaps import variant_mask
    data = _box_scene(times=(0.0, 0.5, 1.0))
    static_box = _box(0.0)
    change, opacity = _occupancy_maps(data, lambda x, t: static_box(x).float() * 50.0)
    assert (opacity > 0.5).any()
    for name in OCCUPANCY_VARIANTS:
        mask, _ = variant_mask(change, data.times, _variant(name), "otsu", 0.0, opacity=opacity)
        assert not mask.any(), name


def test_hits_only_ignores_the_background_and_the_floor_a_drifting_frame():
    from nerfpipe.guided.weightmaps import variant_mask
    times = np.array([0.2, 0.5, 0.8])
    opacity = np.zeros((3, 10))
    opacity[:, :8] = 1.0                         # rays 0-7 meet the object, 8-9 the empty background
    values = np.zeros((3, 10))
    values[:, :8] = 1.0                          # the object's static surface ...
    values[:, :2] = 1.5                          # ... and its moving part
    over_all, _ = variant_mask(values, times, _variant("occupancy"), "otsu", 0.0)
    on_hits, _ = variant_mask(values, times, _variant("occupancy_on_hits"), "otsu", 0.0, opacity=opacity)
    assert over_all[:, :8].all()                 # over all rays Otsu splits the background from the object
    assert on_hits[:, :2].all() and not on_hits[:, 2:].any()
    drift = values.copy()
    drift[1, :8] += 2.0                          # at t = 0.5 the whole object drifts a little
    on_hits, _ = variant_mask(drift, times, _variant("occupancy_on_hits"), "otsu", 0.0, opacity=opacity)
    floored, _ = variant_mask(drift, times, _variant("occupancy_above_floor"), "otsu", 0.0, opacity=opacity)
    assert on_hits[1, :8].all()                  # the drifting frame is marked whole
    assert floored[:, :2].all() and not floored[:, 2:].any()
    with pytest.raises(ValueError, match=r"needs the rays' opacity of shape \(3, 10\), got None"):
        variant_mask(values, times, _variant("occupancy_on_hits"), "otsu", 0.0)


def test_the_threshold_after_t0_cannot_split_frame_0_from_the_rest():
    from nerfpipe.guided.weightmaps import variant_mask
    times = np.array([0.0, 0.5, 1.0])
    values = np.zeros((3, 10))
    values[1:, :] = 1.0                   # every ray after t = 0 has a large sum (a deformation of empty space) ...
    values[1:, :3] = 1.2                  # ... and three rays a little more (the moving part)
    everywhere, _ = variant_mask(values, times, _variant("render"), "otsu", 0.0)
    after, _ = variant_mask(values, times, _variant("render_after_t0"), "otsu", 0.0)
    assert everywhere[1:].all()                                   # over all frames the split is frame 0 vs the rest
    assert after[1:, :3].all() and not after[1:, 3:].any() and not after[0].any()


def test_per_frame_normalisation_finds_a_small_motion_beside_a_large_one():
    from nerfpipe.guided.weightmaps import variant_mask
    times = np.array([0.1, 1.0])
    values = np.full((2, 8), 0.01)
    values[1, 2:] = 0.3                   # a little noise everywhere
    values[0, :2] = 0.2                   # early in a ramp the part has moved a little ...
    values[1, :2] = 4.0                   # ... late a lot
    plain, _ = variant_mask(values, times, _variant("render_after_t0"), "otsu", 0.0)
    normed, _ = variant_mask(values, times, _variant("render_per_frame"), "otsu", 0.0)
    assert not plain[0].any() and normed[0, :2].all() and not normed[:, 2:].any()


def _sweeping_box(data, half=0.3, start=-0.3, travel=0.3):
    """A dark box (half-size ``half``) swept along x from ``start`` by ``travel`` over time on white, seen from
    above: the render along each ray at time t, and which rays of frame 0's camera it covers at time t."""
    from nerfpipe.nerf.cameras import get_rays
    ground = lambda o, d: o + d * (o[:, 2:] / -d[:, 2:])         # where a ray meets z = 0
    box = lambda t: (lambda x: ((x[:, 0] - start - travel * t).abs() < half) & (x[:, 1].abs() < half))
    render = lambda o, d, t: torch.where(box(t)(ground(o, d))[:, None], 0.2, 1.0).expand(-1, 3)
    o, d = (r.reshape(-1, 3) for r in get_rays(data.H, data.W, data.focal, torch.from_numpy(data.poses[0])))
    covered = lambda t: box(t)(ground(o, d)).numpy()
    return render, covered


def test_the_colour_variance_marks_the_rays_something_moves_through():
    from nerfpipe.guided.weightmaps import colour_maps
    data = _box_scene(times=(0.0, 1.0), h=8, w=8)
    render, covered = _sweeping_box(data)
    times = np.linspace(0, 1, 5)
    values = colour_maps(render, data, times, torch.device("cpu"))["colour"].reshape(2, -1)
    seen = np.stack([covered(t) for t in times])
    sometimes = seen.any(axis=0) & ~seen.all(axis=0)
    assert sometimes.any() and ((values[0] > 0) == sometimes).all() and np.array_equal(values[0], values[1])
    with pytest.raises(ValueError, match="at least 2 times"):
        colour_maps(render, data, [0.5], torch.device("cpu"))


def test_the_colour_deviation_marks_where_the_moving_part_is_at_each_frame():
    import dataclasses

    from nerfpipe.guided.weightmaps import colour_maps, variant_mask
    times = (0.0, 0.5, 1.0)
    data = _box_scene(times=times, h=16, w=16)
    render, covered = _sweeping_box(data, half=0.1, start=-0.6, travel=1.2)
    # the training images are the scene itself at each frame's time: dark where the box is then, white elsewhere
    truth = np.stack([covered(t) for t in times])
    data = dataclasses.replace(data, images=np.where(truth[..., None], 0.2, 1.0).reshape(3, 16, 16, 1).repeat(3, -1)
                               .astype(np.float32))
    maps = colour_maps(render, data, np.linspace(0, 1, 9), torch.device("cpu"))
    # the box moves six times its width, so it covers a pixel at no more than 2 of the 9 render times: the median is
    # white everywhere and the deviation is |0.2 - 1| * sqrt(3) exactly where the box is at the frame's time
    dev = maps["colour_deviation"].reshape(3, -1)
    assert np.allclose(dev[truth], 0.8 * np.sqrt(3), atol=1e-6) and np.allclose(dev[~truth], 0.0, atol=1e-6)
    mask, _ = variant_mask(dev, np.array(times), _variant("colour_deviation"), "otsu", 0.0)
    assert mask_scores(mask, truth)["iou"] == 1.0
    swept, _ = variant_mask(maps["colour"].reshape(3, -1), np.array(times), _variant("colour"), "otsu", 0.0)
    assert mask_scores(swept, truth)["iou"] < 1.0         # the variance marks the whole swept band at every frame


def test_otsu_by_hand_on_three_levels():
    from nerfpipe.guided.weightmaps import otsu_threshold
    values = np.array([0.0] * 12 + [0.2] * 2 + [4.0] * 2)
    # splits: {0} | {0.2, 4}: 0.75 * 0.25 * 2.1^2 = 0.827; {0, 0.2} | {4}: 0.875 * 0.125 * (4 - 0.4 / 14)^2 = 1.72
    assert otsu_threshold(values) == pytest.approx(2.1)
    assert otsu_threshold(np.array([3.0, 3.0])) == 3.0 and otsu_threshold(np.array([])) == float("inf")


# ---------------------------------------------------------------------------------------- maps at a lower width
def test_expand_blocks_by_hand():
    from nerfpipe.guided.weightmaps import expand_blocks
    values = np.array([[[1.0, 2.0], [3.0, 4.0]]])                   # (1, 2, 2)
    assert expand_blocks(values, 2).tolist() == [[[1, 1, 2, 2], [1, 1, 2, 2], [3, 3, 4, 4], [3, 3, 4, 4]]]
    assert expand_blocks(values, 1).tolist() == values.tolist()
    with pytest.raises(ValueError, match="factor must be >= 1, got 0"):
        expand_blocks(values, 0)


def test_a_map_at_half_the_width_expanded_covers_the_full_size_motion():
    import dataclasses

    from nerfpipe.guided.weightmaps import expand_blocks, variant_mask
    full = dataclasses.replace(_box_scene(h=32, w=32), focal=80.0)      # the same camera at twice the width
    half = _box_scene(h=16, w=16)
    deformation = lambda x, t: torch.where(_box(float(t[0]))(x)[:, None], torch.tensor([-0.3 * float(t[0]), 0, 0]),
                                           0.0)
    density = lambda x, t: _box(float(t[0]))(x).float() * 50.0
    values = delta_map(deformation, half, 64, torch.device("cpu"), density=density).reshape(len(half), 16, 16)
    expanded = expand_blocks(values, 2).reshape(len(full), -1)
    variant = _variant("render_per_frame")          # at full width this variant's mask is the motion (IoU 1)
    mask, _ = variant_mask(expanded, full.times, variant, "otsu", 0.0)
    iou = mask_scores(mask, _truth(full))["iou"]
    # misses only along the box's edges, where a block straddles it (0.84 here); columns flipped (the box moves along x) far lower
    assert iou > 0.8, iou
    flipped, _ = variant_mask(expanded.reshape(-1, 32, 32)[:, :, ::-1].reshape(len(full), -1), full.times,
                              variant, "otsu", 0.0)
    assert mask_scores(flipped, _truth(full))["iou"] < 0.6


def test_the_map_width_must_divide_the_frames_width():
    from nerfpipe.config.finetune import map_factor
    assert map_factor(DeltaMapConfig(), 400) == 1 and map_factor(DeltaMapConfig(resolution=200), 400) == 2
    for bad in (300, 800):
        with pytest.raises(ConfigError, match=rf"weightmaps\.delta\.resolution: {bad} does not divide "
                                              r"data\.dynamic\.resolution 400; allowed: 0 \(every pixel\)"):
            map_factor(DeltaMapConfig(resolution=bad), 400)

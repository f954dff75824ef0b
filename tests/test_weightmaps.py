"""Weight maps: block MSE by hand on an image whose size is not a multiple of the patch, the power and
normalisation, the delta map of a zero and of a rigid deformation, thresholds and mask scores; config errors."""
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

"""The feature-plane field (nerfpipe/nerf/fields/planes.py): bilinear look-ups against values worked out by hand and
against an independent numpy interpolation, the product across planes, its config keys and learning-rate scale."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from nerfpipe.config.nerf import FieldConfig
from nerfpipe.core.params import ConfigError, build
from nerfpipe.nerf.fields import FIELDS, TriPlaneField, make_field
from nerfpipe.nerf.fields.planes import PLANE_AXES, sample_planes
from nerfpipe.nerf.model import build_model


def _bilinear(plane: np.ndarray, col: float, row: float) -> np.ndarray:
    """plane (C, R, R) at texel coordinates (col, row) in [0, R - 1]: the four-neighbour weighted mean."""
    r = plane.shape[-1]
    c0, r0 = min(int(np.floor(col)), r - 2), min(int(np.floor(row)), r - 2)
    fc, fr = col - c0, row - r0
    return ((1 - fr) * ((1 - fc) * plane[:, r0, c0] + fc * plane[:, r0, c0 + 1])
            + fr * ((1 - fc) * plane[:, r0 + 1, c0] + fc * plane[:, r0 + 1, c0 + 1]))


def test_a_point_between_texels_by_hand():
    # R = 3: u = -1, 0, 1 are texels 0, 1, 2. u = (0.5, -0.5, 0) is texel coordinate (1.5, 0.5, 1.0).
    planes = torch.zeros(3, 1, 3, 3)
    planes[0, 0] = torch.tensor([[1., 2., 3.], [4., 5., 6.], [7., 8., 9.]])    # xy: column u_x, row u_y
    planes[1, 0] = torch.tensor([[0., 0., 0.], [2., 4., 8.], [0., 0., 0.]])    # xz: column u_x, row u_z
    planes[2, 0] = torch.tensor([[0., 0., 0.], [1., 3., 0.], [0., 0., 0.]])    # yz: column u_y, row u_z
    u = torch.tensor([[0.5, -0.5, 0.0]])
    xy = (2 + 3 + 5 + 6) / 4          # rows 0-1, columns 1-2, halfway in both
    xz = (4 + 8) / 2                  # row 1 exactly, columns 1-2 halfway
    yz = (1 + 3) / 2                  # row 1 exactly, columns 0-1 halfway
    assert sample_planes(planes, u).item() == pytest.approx(xy * xz * yz)


def test_texel_centres_return_their_values_and_outside_points_the_border():
    planes = torch.arange(3 * 2 * 4 * 4, dtype=torch.float32).reshape(3, 2, 4, 4)
    u = torch.tensor([[-1.0, 1.0, -1.0], [3.0, -7.0, 1.0]])     # the second is clamped to (1, -1, 1)
    want = [planes[0, :, 3, 0] * planes[1, :, 0, 0] * planes[2, :, 0, 3],
            planes[0, :, 0, 3] * planes[1, :, 3, 3] * planes[2, :, 3, 0]]
    assert torch.allclose(sample_planes(planes, u), torch.stack(want))


def test_random_points_match_an_independent_bilinear_interpolation():
    g = torch.Generator().manual_seed(3)
    planes = torch.rand(3, 5, 7, 7, generator=g)
    u = torch.rand(50, 3, generator=g) * 2 - 1
    got = sample_planes(planes, u).numpy()
    p, uu = planes.numpy().astype(np.float64), u.numpy().astype(np.float64)
    for i in range(len(uu)):
        want = np.ones(5)
        for k, (a, b) in enumerate(PLANE_AXES):
            want *= _bilinear(p[k], (uu[i, a] + 1) / 2 * 6, (uu[i, b] + 1) / 2 * 6)
        np.testing.assert_allclose(got[i], want, rtol=1e-5, atol=1e-6)


def test_shape_errors_name_the_argument():
    with pytest.raises(ValueError, match=r"planes has shape \(2, 4, 8, 8\): expected \(3, C, R, R\)"):
        sample_planes(torch.zeros(2, 4, 8, 8), torch.zeros(5, 3))
    with pytest.raises(ValueError, match="u"):
        sample_planes(torch.zeros(3, 4, 8, 8), torch.zeros(5, 2))
    with pytest.raises(ValueError, match=r"resolutions must be one or more plane sides >= 2"):
        TriPlaneField(resolutions=(1, 8))
    with pytest.raises(TypeError, match=r"make_field\('planes'\).*skips"):
        make_field("planes", resolutions=(8,), skips=(4,))


def test_parameter_count_by_hand_and_points_scale_with_the_bound():
    f = TriPlaneField(resolutions=(8, 16), channels=4, depth=2, width=32, dir_freqs=4, bound=2.0)
    planes = 3 * 4 * (8 * 8 + 16 * 16)
    density = (8 * 32 + 32) + (32 * 16 + 16)                    # [4 channels x 2 scales] -> 32 -> 1 + 15
    colour = ((15 + 27) * 32 + 32) + (32 * 32 + 32) + (32 * 3 + 3)   # [15 features, PE(d) 3 + 3*2*4] -> 32 -> 32 -> 3
    assert sum(p.numel() for p in f.parameters()) == planes + density + colour
    x = torch.tensor([[1.0, -2.0, 0.5]])
    want = torch.cat([sample_planes(p, x / 2.0) for p in f.planes], dim=-1)
    assert torch.equal(f.features(x), want)


def test_outputs_ranges_fp32_and_gradients_reach_every_plane():
    torch.manual_seed(0)
    f = make_field("planes", resolutions=(8, 16), channels=4, depth=2, width=16)
    x = torch.rand(2, 32, 3) * 3 - 1.5
    d = torch.nn.functional.normalize(torch.randn(2, 32, 3), dim=-1)
    rgb, sigma = f(x, d)
    assert rgb.shape == (2, 32, 3) and sigma.shape == (2, 32)
    assert ((rgb >= 0) & (rgb <= 1)).all() and (sigma > 0).all()
    (rgb.sum() + sigma.sum()).backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in f.parameters())
    with torch.autocast("cpu", dtype=torch.bfloat16):
        rgb16, sigma16 = f(x, d)
        assert torch.equal(f.density(x), sigma16.reshape(-1))      # density() returns (N,), flat
    assert rgb16.dtype == torch.float32 and sigma16.dtype == torch.float32
    with pytest.raises(ValueError, match="uses view directions"):
        f(x, None)


def test_truncated_exp_keeps_large_densities_from_blowing_up_the_gradient():
    from nerfpipe.nerf.fields.planes import TruncExp
    x = torch.tensor([0.0, 20.0], requires_grad=True)
    y = TruncExp.apply(x)
    y.sum().backward()
    assert torch.allclose(y.detach(), torch.exp(torch.tensor([0.0, 20.0])))
    assert torch.allclose(x.grad, torch.exp(torch.tensor([0.0, 15.0])))


def _cfg(**kw) -> FieldConfig:
    base = dict(field="planes", depth=2, width=16, skips=[], plane_resolutions=[8, 16], plane_channels=4,
                point_sampler="occupancy", n_coarse=32)
    return build(FieldConfig, {**base, **kw}, "train_static.variants.p")


def test_config_keys_belong_to_their_field():
    cfg = _cfg()
    assert FIELDS["planes"].kwargs(cfg) == dict(resolutions=(8, 16), channels=4, depth=2, width=16, dir_freqs=4, bound=1.5)
    assert isinstance(build_model(cfg, torch.device("cpu")).coarse, TriPlaneField)
    with pytest.raises(ConfigError, match=r"p\.plane_resolutions: missing; field 'planes' needs it"):
        _cfg(plane_resolutions=None)
    with pytest.raises(ConfigError, match=r"p\.plane_channels: only planes, kplanes and planes_deform use it; "
                                          r"remove it for field 'nerf5d'"):
        _cfg(field="nerf5d", plane_resolutions=None)
    with pytest.raises(ConfigError, match=r"p\.skips: field 'planes' has no PE\(x\) trunk"):
        _cfg(depth=8, skips=[4])
    with pytest.raises(ConfigError, match=r"p\.plane_resolutions"):
        _cfg(plane_resolutions=[1, 16])


def test_a_planes_member_trains_at_lr_scale_times_the_stage_rate(tiny_static_scene, tmp_path):
    from nerfpipe.config.nerf import NeRFTrainConfig
    from nerfpipe.data.loader import load_scene
    from nerfpipe.training.trainer import train_nerf
    train, val = load_scene(tiny_static_scene, "train"), load_scene(tiny_static_scene, "val")
    cfg = NeRFTrainConfig(steps=4, batch_rays=64, lr=1e-3, lr_final=1e-4, precision="fp32", eval_every=4,
                          eval_views=1, checkpoint_every=4, grid_update_every=2)
    field = _cfg(lr_scale=2.5, grid_resolution=16)
    train_nerf(field, cfg, train, val, tmp_path / "run", seed=0, device=torch.device("cpu"), progress=False)
    state = torch.load(tmp_path / "run" / "model.pt", weights_only=False)
    group = state["optimizer"]["param_groups"][0]
    assert group["initial_lr"] == pytest.approx(2.5e-3)
    assert group["lr"] == pytest.approx(2.5e-3 * (1e-4 / 1e-3) ** (4 / 4))     # decayed to lr_final x 2.5
    assert state["field_config"]["field"] == "planes" and state["field_config"]["lr_scale"] == 2.5

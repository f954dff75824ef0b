"""The space-time planes fields (nerfpipe/nerf/fields/spacetime.py): look-ups against hand-computed bilinear values,
the regularisers on constructed planes, the sparsity term driving a time-independent fit to static time planes,
the deformation variant's dx, and the config keys of both members."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from nerfpipe.config.nerf import FieldConfig
from nerfpipe.core.params import ConfigError, build
from nerfpipe.nerf.fields import FIELDS, PlanesDeformField, SpaceTimePlanesField
from nerfpipe.nerf.fields.planes import sample_planes
from nerfpipe.nerf.fields.spacetime import SpaceTimePlanes, plane_tv, sample_time_planes, time_smoothness, time_sparsity
from nerfpipe.nerf.model import build_model


def test_a_point_and_time_between_texels_by_hand():
    # R = 3 space texels (u = -1, 0, 1), T = 5 time texels (t = 0, .25, .5, .75, 1, i.e. v = -1 .. 1).
    q = torch.zeros(3, 1, 5, 3)
    q[0, 0] = torch.arange(15, dtype=torch.float32).reshape(5, 3)         # xt: column u_x, row t
    q[1, 0] = 2.0                                                         # yt: constant
    q[2, 0, 2] = torch.tensor([1.0, 3.0, 5.0])                            # zt: only the t = 0.5 row is non-zero
    u = torch.tensor([[0.5, 0.0, -0.5]])
    t = torch.tensor([[0.375]])                                           # halfway between rows 1 and 2
    v = 2 * t - 1
    xt = (4 + 5 + 7 + 8) / 4          # rows 1-2, columns 1-2 (u_x = 0.5 is column 1.5), halfway in both
    yt = 2.0
    zt = 0.5 * (1 + 3) / 2            # row 2 holds (1 + 3) / 2 at column 0.5, row 1 holds 0
    assert sample_time_planes(q, u, v).item() == pytest.approx(xt * yt * zt)


def test_random_points_match_an_independent_bilinear_interpolation():
    g = torch.Generator().manual_seed(5)
    q = torch.rand(3, 4, 6, 9, generator=g)
    u = torch.rand(40, 3, generator=g) * 2 - 1
    v = torch.rand(40, 1, generator=g) * 2 - 1
    got = sample_time_planes(q, u, v).numpy()
    p = q.numpy().astype(np.float64)
    for i in range(40):
        want = np.ones(4)
        row = (v[i, 0].item() + 1) / 2 * 5
        r0 = min(int(np.floor(row)), 4)
        fr = row - r0
        for k in range(3):
            col = (u[i, k].item() + 1) / 2 * 8
            c0 = min(int(np.floor(col)), 7)
            fc = col - c0
            r1 = min(r0 + 1, 5)
            want *= ((1 - fr) * ((1 - fc) * p[k, :, r0, c0] + fc * p[k, :, r0, c0 + 1])
                     + fr * ((1 - fc) * p[k, :, r1, c0] + fc * p[k, :, r1, c0 + 1]))
        np.testing.assert_allclose(got[i], want, rtol=1e-5, atol=1e-6)


def test_features_are_space_times_time_products_per_scale_and_start_static():
    torch.manual_seed(0)
    planes = SpaceTimePlanes((4, 8), time_resolution=5, channels=3, bound=2.0)
    x = torch.rand(10, 3) * 4 - 2
    t0, t1 = torch.zeros(10, 1), torch.ones(10, 1)
    # fresh time planes are 1: the features are the static planes' at every time
    want = torch.cat([sample_planes(p, x / 2.0) for p in planes.space], dim=-1)
    assert torch.allclose(planes.features(x, t0), want) and torch.allclose(planes.features(x, t1), want)
    with torch.no_grad():
        planes.time[1][0].mul_(2.0)            # scale 1's xt plane doubled: its channels double, scale 0's do not
    f = planes.features(x, t1)
    assert torch.allclose(f[:, :3], want[:, :3]) and torch.allclose(f[:, 3:], 2 * want[:, 3:])
    assert planes.out_dim == 6


def test_regularisers_on_constructed_planes():
    rows = torch.arange(4, dtype=torch.float32)
    ramp = rows[:, None].expand(4, 5).reshape(1, 1, 4, 5)      # +1 per row, constant along rows
    assert plane_tv(ramp).item() == pytest.approx(1.0)          # vertical differences 1, horizontal 0
    assert plane_tv(torch.full((2, 3, 6, 6), 7.0)).item() == 0.0
    checker = ((torch.arange(3)[:, None] + torch.arange(3)) % 2).float().reshape(1, 1, 3, 3)
    assert plane_tv(checker).item() == pytest.approx(2.0)       # every neighbour differs by 1, both ways
    linear = 3.0 * rows[:, None].expand(4, 2).reshape(1, 1, 4, 2)
    assert time_smoothness(linear).item() == pytest.approx(0.0, abs=1e-12)   # constant velocity: no penalty
    quadratic = (rows ** 2)[:, None].expand(4, 2).reshape(1, 1, 4, 2)
    assert time_smoothness(quadratic).item() == pytest.approx(4.0)           # second difference 2 everywhere
    assert time_sparsity(torch.ones(3, 2, 5, 4)).item() == 0.0
    assert time_sparsity(torch.full((3, 2, 5, 4), 0.25)).item() == pytest.approx(0.75)
    with pytest.raises(ValueError, match=">= 3 time texels"):
        time_smoothness(torch.ones(1, 1, 2, 4))


def test_the_penalty_weights_each_regulariser():
    planes = SpaceTimePlanes((4,), 5, 2, 1.5, tv_weight=2.0, time_smooth_weight=3.0, time_l1_weight=5.0)
    with torch.no_grad():
        planes.time[0].mul_(0.5)
    r = planes.regularisation()
    assert r["time_sparsity"].item() == pytest.approx(0.5)
    assert planes.penalty().item() == pytest.approx(2 * r["tv"].item() + 3 * r["time_smoothness"].item() + 5 * 0.5)
    assert SpaceTimePlanes((4,), 5, 2, 1.5).penalty() is None


def _fit_static_target(time_l1_weight: float, steps: int = 150) -> float:
    """Fit the features of a perturbed field to a time-independent target; mean |1 - Q| of its time planes after."""
    g = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    planes = SpaceTimePlanes((6,), time_resolution=6, channels=2, bound=1.0, time_l1_weight=time_l1_weight)
    with torch.no_grad():
        planes.time[0].add_(0.3 * torch.randn(planes.time[0].shape, generator=g))
    target = SpaceTimePlanes((6,), time_resolution=6, channels=2, bound=1.0)      # time planes 1: static
    opt = torch.optim.Adam(planes.parameters(), lr=0.02)
    for _ in range(steps):
        x = torch.rand(256, 3, generator=g) * 2 - 1
        t = torch.rand(256, 1, generator=g)
        with torch.no_grad():
            want = target.features(x, t)
        loss = (planes.features(x, t) - want).square().mean()
        penalty = planes.penalty()
        if penalty is not None:
            loss = loss + penalty
        opt.zero_grad()
        loss.backward()
        opt.step()
    return time_sparsity(planes.time[0]).item()


def test_sparsity_drives_the_time_planes_of_a_time_independent_scene_to_static():
    start = 0.3 * np.sqrt(2 / np.pi)                     # E|N(0, 0.3)|: the perturbation's mean |1 - Q|
    with_sparsity, without = _fit_static_target(0.05), _fit_static_target(0.0)
    assert with_sparsity < 0.25 * start                 # the time planes back near 1: a static field
    assert with_sparsity < 0.5 * without                 # and the sparsity term, not the fit, put them there


def test_kplanes_field_shapes_penalty_in_training_only_and_gradients():
    torch.manual_seed(0)
    f = SpaceTimePlanesField((4, 8), time_resolution=5, channels=3, depth=1, width=16, tv_weight=1e-3,
                             time_smooth_weight=1e-3, time_l1_weight=1e-3)
    x = torch.rand(2, 7, 3) * 3 - 1.5
    d = torch.nn.functional.normalize(torch.randn(2, 7, 3), dim=-1)
    t = torch.rand(2, 7, 1)
    rgb, sigma = f(x, d, t)
    assert rgb.shape == (2, 7, 3) and sigma.shape == (2, 7) and (sigma > 0).all()
    assert f.penalty is not None
    (rgb.sum() + sigma.sum() + f.penalty).backward()
    assert all(p.grad is not None for p in f.parameters())
    assert torch.equal(f.density(x, t), sigma.reshape(-1))
    f.eval()
    f(x, d, t)
    assert f.penalty is None
    with pytest.raises(ValueError, match="needs t"):
        f(x, d, None)


def test_planes_deform_starts_static_and_is_exactly_static_at_t0():
    torch.manual_seed(0)
    f = FIELDS["planes_deform"].construct(resolutions=(4, 8), channels=3, depth=1, width=16, dir_freqs=2,
                                          bound=1.5, deform_resolutions=(4,), time_resolution=5, deform_depth=1,
                                          deform_width=8, tv_weight=0.0, time_smooth_weight=0.0,
                                          time_l1_weight=0.0)
    assert isinstance(f, PlanesDeformField)
    x = torch.rand(20, 3) * 3 - 1.5
    t = torch.rand(20, 1)
    assert torch.equal(f.deformation(x, t), torch.zeros(20, 3))            # zero head: a static field at first
    with torch.no_grad():
        f.deform.head.bias.fill_(0.1)
    t[:5] = 0.0
    dx = f.deformation(x, t)
    assert torch.equal(dx[:5], torch.zeros(5, 3)) and torch.allclose(dx[5:], torch.full((15, 3), 0.1))
    d = torch.nn.functional.normalize(torch.randn(20, 3), dim=-1)
    rgb, sigma = f(x, d, t)
    want_rgb, want_sigma = f.canonical(x + dx, d)
    assert torch.equal(rgb, want_rgb) and torch.equal(sigma, want_sigma)


def _cfg(**kw) -> FieldConfig:
    base = dict(field="kplanes", depth=1, width=16, skips=[], plane_resolutions=[8, 16], plane_channels=4,
                time_resolution=5, tv_weight=1e-4, time_smooth_weight=1e-3, time_l1_weight=1e-4,
                point_sampler="occupancy", n_coarse=32)
    return build(FieldConfig, {**base, **kw}, "pretrain.models.k")


def test_config_keys_belong_to_their_fields():
    model = build_model(_cfg(), torch.device("cpu"))
    assert isinstance(model.coarse, SpaceTimePlanesField) and model.uses_time
    deform = _cfg(field="planes_deform", deform_plane_resolutions=[8], deform_depth=1, deform_width=16)
    assert isinstance(build_model(deform, torch.device("cpu")).coarse, PlanesDeformField)
    assert FIELDS["planes_deform"].deforms and FIELDS["dnerf"].deforms and not FIELDS["kplanes"].deforms
    with pytest.raises(ConfigError, match=r"k\.time_resolution: missing; field 'kplanes' needs it"):
        _cfg(time_resolution=None)
    with pytest.raises(ConfigError, match=r"k\.deform_plane_resolutions: only planes_deform use it"):
        _cfg(deform_plane_resolutions=[8])
    with pytest.raises(ConfigError, match=r"k\.time_resolution"):
        _cfg(time_resolution=2)
    with pytest.raises(ConfigError, match=r"k\.tv_weight: only kplanes and planes_deform use it"):
        _cfg(field="planes", time_resolution=None, time_smooth_weight=None, time_l1_weight=None)

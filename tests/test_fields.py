"""Fields: input dependence of each variant, D-NeRF's exact canonical frame at t = 0, parameter counts."""
from __future__ import annotations

import pytest
import torch

from nerfpipe.nerf.fields import DNeRFField, NeRFField, make_field
from nerfpipe.nerf.render import render_rays


def _inputs(n=64, seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.rand(n, 3, generator=g) * 2 - 1
    d = torch.nn.functional.normalize(torch.randn(n, 3, generator=g), dim=-1)
    t = torch.rand(n, 1, generator=g)
    return x, d, t


def _small(kind, **kw):
    torch.manual_seed(0)
    return make_field(kind, depth=3, width=32, **kw)


def _linear(i, o):
    return i * o + o


def test_nerf5d_report_parameter_count_and_skip_layer_by_hand():
    # PE(x): 3 + 3*2*10 = 63, PE(d): 3 + 3*2*4 = 27 (identity term included, as nerf-pytorch)
    x_dim, d_dim, w = 3 + 3 * 2 * 10, 3 + 3 * 2 * 4, 256
    trunk = _linear(x_dim, w) + 4 * _linear(w, w) + _linear(w + x_dim, w) + 2 * _linear(w, w)   # 6th layer: skip
    heads = _linear(w, 1) + _linear(w, w) + _linear(w + d_dim, w // 2) + _linear(w // 2, 3)
    expected = trunk + heads
    assert expected == 595_844                      # nerf-pytorch's coarse model count
    field = make_field("nerf5d")
    assert sum(p.numel() for p in field.parameters()) == expected
    # a count cannot tell where the skip is: nerf-pytorch feeds [x, h] to the sixth linear layer (index 5)
    assert [layer.in_features for layer in field.trunk.layers] == [x_dim] + [w] * 4 + [w + x_dim] + [w] * 2


def test_dnerf_deformation_skip_rejoins_encoded_x_only():
    # official D-NeRF create_time_net: in_channels += input_ch (PE(x) only, not PE(t)) after layer i in skips
    f = make_field("dnerf", depth=8, width=64, deform_depth=8, deform_width=32, deform_skips=(4,), time_freqs=10)
    x_dim, t_dim = 63, 1 + 2 * 10
    assert [layer.in_features for layer in f.deform.layers] == [x_dim + t_dim] + [32] * 4 + [32 + x_dim] + [32] * 2


def test_nerf3d_and_nope_and_tnerf_parameter_counts_by_hand():
    w = 32
    nerf3d = make_field("nerf3d", depth=3, width=w, skips=())
    assert sum(p.numel() for p in nerf3d.parameters()) == (
        _linear(63, w) + 2 * _linear(w, w) + _linear(w, 1) + _linear(w, w) + _linear(w, w // 2) + _linear(w // 2, 3))
    tnerf = make_field("tnerf", depth=3, width=w, skips=(), time_freqs=2)
    in_dim = 63 + (1 + 2 * 2)                       # [PE(x), PE(t)] with L_t = 2
    assert tnerf.trunk.layers[0].in_features == in_dim
    assert sum(p.numel() for p in tnerf.parameters()) == (
        _linear(in_dim, w) + 2 * _linear(w, w) + _linear(w, 1) + _linear(w, w) + _linear(w + 27, w // 2)
        + _linear(w // 2, 3))


def test_nerf5d_nope_takes_raw_xyz_and_directions():
    f = make_field("nerf5d_nope", depth=3, width=32)
    assert f.trunk.layers[0].in_features == 3
    assert f.rgb_hidden.in_features == 32 + 3


def test_outputs_ranges_shapes_and_fp32():
    for kind in ("nerf5d", "nerf3d", "nerf5d_nope", "tnerf", "dnerf"):
        f = _small(kind)
        x, d, t = _inputs()
        rgb, sigma = f(x, d, t)
        assert rgb.shape == (64, 3) and sigma.shape == (64,), kind
        assert ((rgb >= 0) & (rgb <= 1)).all() and (sigma >= 0).all(), kind
        with torch.autocast("cpu", dtype=torch.bfloat16):
            rgb16, sigma16 = f(x, d, t)
        assert rgb16.dtype == torch.float32 and sigma16.dtype == torch.float32, kind


def test_nerf3d_is_invariant_to_view_direction():
    f = _small("nerf3d")
    x, d, _ = _inputs()
    assert not f.uses_directions
    rgb_a, sig_a = f(x, d, None)
    rgb_b, sig_b = f(x, -d.flip(0), None)
    rgb_c, _ = f(x, None, None)
    assert torch.equal(rgb_a, rgb_b) and torch.equal(sig_a, sig_b) and torch.equal(rgb_a, rgb_c)


def test_nerf5d_colour_depends_on_direction_density_does_not():
    f = _small("nerf5d")
    x, d, _ = _inputs()
    rgb_a, sig_a = f(x, d, None)
    rgb_b, sig_b = f(x, -d, None)
    assert (rgb_a - rgb_b).abs().max() > 1e-4
    assert torch.equal(sig_a, sig_b)                  # NeRF: sigma is a function of x only


def test_tnerf_depends_on_time():
    f = _small("tnerf")
    assert f.uses_time
    x, d, t = _inputs()
    rgb_a, sig_a = f(x, d, t)
    rgb_b, sig_b = f(x, d, 1 - t)
    assert (rgb_a - rgb_b).abs().max() > 1e-4
    with pytest.raises(ValueError, match="uses time"):
        f(x, d, None)


@pytest.mark.parametrize("bf16", [False, True])
def test_dnerf_deformation_exactly_zero_at_t0(bf16):
    f = _small("dnerf")
    # push the deformation away from zero so a non-exact zero would show
    with torch.no_grad():
        f.deform.head.bias.fill_(0.3)
    x, _, t = _inputs(256)
    ctx = torch.autocast("cpu", dtype=torch.bfloat16) if bf16 else torch.autocast("cpu", enabled=False)
    with ctx:
        dx0 = f.deformation(x, torch.zeros(256, 1))
        dx1 = f.deformation(x, t + 0.01)
    assert dx0.dtype == torch.float32
    assert torch.count_nonzero(dx0) == 0
    assert (dx1.abs().sum(dim=-1) > 0).all()
    # mixed times in one batch: zero exactly where t == 0 only
    tm = t.clone()
    tm[::2] = 0.0
    dxm = f.deformation(x, tm)
    assert torch.count_nonzero(dxm[::2]) == 0 and (dxm[1::2].abs().sum(dim=-1) > 0).all()
    # at t = 0 the field is the canonical field, bit for bit
    _, d, _ = _inputs(256)
    rgb, sigma = f(x, d, torch.zeros(256, 1))
    rgb_c, sigma_c = f.canonical(x, d, None)
    assert torch.equal(rgb, rgb_c) and torch.equal(sigma, sigma_c)


def test_dnerf_with_zero_deformation_renders_as_canonical():
    f = _small("dnerf")
    with torch.no_grad():
        f.deform.head.weight.zero_()
        f.deform.head.bias.zero_()
    g = torch.Generator().manual_seed(3)
    rays_o = torch.randn(16, 3, generator=g) * 0.1 + torch.tensor([0.0, 0.0, -2.0])
    rays_d = torch.tensor([0.0, 0.0, 1.0]) + 0.2 * torch.randn(16, 3, generator=g)
    times = torch.rand(16, 1, generator=g) + 0.1
    kw = dict(near=0.5, far=3.5, n_coarse=16, n_fine=8, perturb=False, white_background=True)
    out = render_rays(rays_o, rays_d, coarse=f, times=times, **kw)
    ref = render_rays(rays_o, rays_d, coarse=f.canonical, **kw)
    for key in ("coarse", "fine"):
        for k in ("rgb", "depth", "acc", "weights"):
            assert torch.equal(out[key][k], ref[key][k]), (key, k)


def test_dnerf_deformation_moves_the_canonical_query():
    f = _small("dnerf")
    x, d, t = _inputs()
    t = t + 0.1
    dx = f.deformation(x, t)
    rgb, sigma = f(x, d, t)
    rgb_c, sigma_c = f.canonical(x + dx, d, None)
    torch.testing.assert_close(rgb, rgb_c)
    torch.testing.assert_close(sigma, sigma_c)


def test_dnerf_needs_a_static_canonical_and_make_field_rejects_unknown_kinds():
    with pytest.raises(ValueError, match="must be static"):
        DNeRFField(NeRFField(depth=2, width=8, skips=(), time_freqs=2), deform_depth=2, deform_width=8,
                   deform_skips=())
    with pytest.raises(ValueError, match="unknown field kind 'nerf6d'.*nerf5d"):
        make_field("nerf6d")
    with pytest.raises(TypeError, match="make_field\\('nerf5d'\\)"):
        make_field("nerf5d", widht=3)


def test_field_shape_errors_name_the_argument():
    f = _small("nerf5d")
    with pytest.raises(ValueError, match=r"x: expected last dimension 3, got shape \(4, 2\)"):
        f(torch.zeros(4, 2), torch.zeros(4, 3), None)
    with pytest.raises(ValueError, match=r"d has shape \(5, 3\)"):
        f(torch.zeros(4, 3), torch.zeros(5, 3), None)
    with pytest.raises(ValueError, match="uses view directions"):
        f(torch.zeros(4, 3), None, None)


def test_gradients_flow_to_all_parameters():
    f = _small("dnerf")
    x, d, t = _inputs()
    rgb, sigma = f(x, d, t + 0.1)
    (rgb.sum() + torch.nn.functional.softplus(sigma).sum()).backward()
    missing = [n for n, p in f.named_parameters() if p.grad is None]
    assert not missing


@pytest.mark.parametrize("kind", ["nerf5d", "nerf3d", "nerf5d_nope", "tnerf", "dnerf"])
def test_density_alone_equals_the_density_of_a_full_forward(kind):
    # the occupancy grid queries field.density: it must be the very sigma the renderer composites
    f = _small(kind, **({"time_freqs": 3} if kind == "tnerf" else {}))
    x, d, t = _inputs(128)
    t = t + 0.05                                          # away from D-NeRF's exact t = 0 canonical frame
    _, sigma = f(x, d, t)
    assert torch.equal(f.density(x, t), sigma)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        _, sigma16 = f(x, d, t)
        assert torch.equal(f.density(x, t), sigma16)


def test_a_zero_deformation_head_starts_as_a_static_nerf_and_still_learns_motion():
    torch.manual_seed(0)
    f = make_field("dnerf", depth=2, width=16, skips=(), deform_depth=2, deform_width=16, deform_skips=(),
                   time_freqs=4, deform_head_init="zero")
    torch.manual_seed(0)
    uniform = make_field("dnerf", depth=2, width=16, skips=(), deform_depth=2, deform_width=16, deform_skips=(),
                         time_freqs=4)
    x, t = torch.rand(64, 3) * 2 - 1, torch.rand(64, 1) * 0.9 + 0.1          # every t > 0
    assert uniform.deformation(x, t).abs().min() > 0                            # torch's init: a random warp
    assert torch.equal(f.deformation(x, t), torch.zeros(64, 3))
    # the head's gradient is the hidden features times dL/ddx, not 0: one step moves dx off 0 for t > 0 only
    target = torch.full((64, 3), 0.1)
    loss = (f.deformation(x, t) - target).square().mean()
    loss.backward()
    assert f.deform.head.weight.grad.abs().sum() > 0
    with torch.no_grad():
        for p in f.deform.parameters():
            p -= 0.1 * p.grad if p.grad is not None else 0
    assert f.deformation(x, t).abs().min() > 0
    assert torch.equal(f.deformation(x, torch.zeros(64, 1)), torch.zeros(64, 3))
    with pytest.raises(ValueError, match="deform_head_init: 'normal'; allowed: 'uniform', 'zero'"):
        make_field("dnerf", depth=2, width=16, skips=(), deform_head_init="normal")


def test_the_deformation_has_its_own_pe_frequencies():
    from nerfpipe.nerf.fields import make_field
    kw = dict(depth=2, width=16, xyz_freqs=10, dir_freqs=4, time_freqs=4, deform_depth=2, deform_width=16,
              deform_skips=())
    own = make_field("dnerf", deform_xyz_freqs=4, **kw)
    shared = make_field("dnerf", **kw)
    # PE(x) with the input: 3 + 2 * 3 * F values; the canonical field keeps its 10 either way
    assert own.xyz_enc.out_dim == 3 + 6 * 4 and shared.xyz_enc.out_dim == 3 + 6 * 10
    assert own.deform.layers[0].in_features == 3 + 6 * 4 + 1 + 2 * 4    # + PE(t) with its input
    assert own.canonical.xyz_enc.out_dim == shared.canonical.xyz_enc.out_dim == 3 + 6 * 10


@pytest.mark.parametrize("kind", ["nerf5d", "tnerf", "dnerf"])
def test_softplus_density_keeps_a_gradient_where_relu_has_none(kind):
    # a field whose raw density is negative everywhere (an empty scene): relu gives sigma 0 and no gradient, so
    # training cannot bring it back; softplus gives log(1 + e^raw) > 0 and a gradient e^raw / (1 + e^raw)
    x, d, t = _inputs(32)
    t = t + 0.05
    grads = {}
    for activation in ("relu", "softplus"):
        f = _small(kind, sigma_activation=activation, **({"time_freqs": 3} if kind == "tnerf" else {}))
        nerf = f.canonical if isinstance(f, DNeRFField) else f
        with torch.no_grad():
            nerf.sigma_head.weight.zero_()
            nerf.sigma_head.bias.fill_(-2.0)
        _, sigma = f(x, d, t)
        expected = 0.0 if activation == "relu" else float(torch.log1p(torch.exp(torch.tensor(-2.0))))
        assert torch.allclose(sigma, torch.full_like(sigma, expected), atol=1e-6)
        sigma.sum().backward()
        grads[activation] = nerf.sigma_head.bias.grad.item()
    assert grads["relu"] == 0.0
    assert grads["softplus"] == pytest.approx(32 / (1 + float(torch.exp(torch.tensor(2.0)))), rel=1e-5)


def test_sigma_activation_reaches_the_field_from_its_config():
    from nerfpipe.config.nerf import FieldConfig
    from nerfpipe.nerf.fields import field_from_config
    cfg = FieldConfig(field="dnerf", depth=2, width=16, skips=(), time_freqs=2, deform_depth=2, deform_width=16,
                      deform_skips=(), deform_xyz_freqs=2, deform_l1=0.0, deform_head_init="zero",
                      sigma_activation="softplus")
    assert field_from_config(cfg).canonical.sigma_activation == "softplus"
    with pytest.raises(ValueError, match="sigma_activation"):
        make_field("nerf5d", depth=2, width=16, sigma_activation="exp")

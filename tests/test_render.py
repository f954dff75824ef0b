"""Renderer core: closed forms for volume rendering, sampler distributions, shape errors."""
from __future__ import annotations

import math

import pytest
import torch

from nerfpipe.nerf.render import (
    hierarchical_samples,
    render_image,
    render_rays,
    sample_pdf,
    stratified_samples,
    volume_render,
)
from nerfpipe.nerf.render.volume import on_background, recomposite
from tests.conftest import RecordingField


def _slab(sigma_val: float, length: float, n: int, d_norm: float = 1.0):
    """Samples t_i = i L / n, i = 0..n-1, with density sigma_val on the first n-1 intervals and 0 on the last sample,
    so the ray crosses exactly a slab of world thickness (n-1) L / n * |d|."""
    t = torch.linspace(0.0, length, n + 1)[:-1][None, :]
    sigma = torch.full((1, n), sigma_val)
    sigma[0, -1] = 0.0                                     # last interval is 1e10 long: keep it empty
    rays_d = torch.tensor([[d_norm, 0.0, 0.0]])
    thickness = (n - 1) * length / n * d_norm
    return sigma, t, rays_d, thickness


@pytest.mark.parametrize("sigma_val", [0.1, 1.0, 5.0])
@pytest.mark.parametrize("length", [0.5, 2.0])
def test_constant_slab_opacity_matches_beer_lambert(sigma_val, length):
    sigma, t, rays_d, thickness = _slab(sigma_val, length, 64)
    rgb = torch.full((1, 64, 3), 0.25)
    out = volume_render(sigma, rgb, t, rays_d, white_background=False)
    expected = 1.0 - math.exp(-sigma_val * thickness)
    assert out["acc"].item() == pytest.approx(expected, rel=1e-4, abs=1e-6)
    # constant colour: composited colour is colour * opacity
    assert out["rgb"][0].tolist() == pytest.approx([0.25 * expected] * 3, rel=1e-4, abs=1e-6)


def test_slab_uses_world_distance_of_unnormalised_rays():
    # |d| = 2 doubles the world thickness of the same t range: opacity 1 - exp(-sigma * 2 * thickness_t)
    sigma, t, rays_d, thickness = _slab(0.7, 1.0, 32, d_norm=2.0)
    out = volume_render(sigma, torch.zeros(1, 32, 3), t, rays_d, white_background=False)
    assert out["acc"].item() == pytest.approx(1.0 - math.exp(-0.7 * thickness), rel=1e-4)


def test_single_opaque_sample_takes_all_weight_colour_and_depth():
    t = torch.tensor([[1.0, 2.0, 3.0, 4.0]])
    sigma = torch.tensor([[0.0, 1e4, 0.0, 3.0]])            # 1e4 * 1.0 -> alpha = 1 in fp32
    rgb = torch.tensor([[[0.9, 0.9, 0.9], [0.2, 0.4, 0.6], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    out = volume_render(sigma, rgb, t, torch.tensor([[0.0, 0.0, 1.0]]), white_background=False)
    assert out["weights"][0].tolist() == pytest.approx([0.0, 1.0, 0.0, 0.0], abs=1e-6)
    assert out["rgb"][0].tolist() == pytest.approx([0.2, 0.4, 0.6], abs=1e-6)
    assert out["depth"].item() == pytest.approx(2.0, abs=1e-5)
    assert out["acc"].item() == pytest.approx(1.0, abs=1e-6)


def test_white_background_adds_one_minus_acc():
    g = torch.Generator().manual_seed(1)
    sigma = torch.rand(5, 8, generator=g) * 0.3
    rgb = torch.rand(5, 8, 3, generator=g)
    t = torch.sort(torch.rand(5, 8, generator=g) * 4 + 2, dim=-1).values
    t[:, -1] = t[:, -2] + 0.1
    sigma[:, -1] = 0.0                                      # leave some transparency on every ray
    rays_d = torch.randn(5, 3, generator=g)
    black = volume_render(sigma, rgb, t, rays_d, white_background=False)
    white = volume_render(sigma, rgb, t, rays_d, white_background=True)
    assert (black["acc"] < 0.999).all()
    torch.testing.assert_close(white["rgb"], black["rgb"] + (1 - black["acc"])[:, None])
    torch.testing.assert_close(white["weights"], black["weights"])


def test_recomposite_puts_a_pixel_on_another_background_by_hand():
    # colour (0.2, 0.4, 0.6) at opacity 0.5: on white (0.6, 0.7, 0.8), on black (0.1, 0.2, 0.3); on green (0, 1, 0)
    # it is (0.1, 0.2 + 0.5, 0.3)
    alpha, green = torch.tensor([0.5]), torch.tensor([[0.0, 1.0, 0.0]])
    expected = [0.1, 0.7, 0.3]
    on_white = recomposite(torch.tensor([[0.6, 0.7, 0.8]]), alpha, white_background=True, background=green)
    on_black = recomposite(torch.tensor([[0.1, 0.2, 0.3]]), alpha, white_background=False, background=green)
    assert on_white[0].tolist() == pytest.approx(expected, abs=1e-6)
    assert on_black[0].tolist() == pytest.approx(expected, abs=1e-6)
    with pytest.raises(ValueError, match="alpha has shape"):
        recomposite(torch.ones(2, 3), torch.ones(3), white_background=True, background=torch.ones(2, 3))


def test_on_background_adds_the_colour_where_the_ray_is_clear():
    rendered = {"rgb": torch.tensor([[0.1, 0.1, 0.1]]), "acc": torch.tensor([0.25])}
    out = on_background(rendered, torch.tensor([[1.0, 0.0, 0.0]]))
    assert out["rgb"][0].tolist() == pytest.approx([0.1 + 0.75, 0.1, 0.1], abs=1e-6)
    assert out["acc"] is rendered["acc"]


def test_white_fog_gets_no_density_gradient_on_white_but_does_on_a_random_background():
    # the trap of a mostly-white scene (dnerf/jumpingjacks): white colour everywhere makes any density render white,
    # so nothing pushes the fog away; on a random background the fog shows and its density gets a gradient
    t = torch.linspace(2.0, 6.0, 16)[None].repeat(4, 1)
    rays_d = torch.tensor([[0.0, 0.0, -1.0]]).repeat(4, 1)
    rgb = torch.ones(4, 16, 3)
    target_white = torch.ones(4, 3)                      # background pixels on white
    grads = {}
    for name in ("white", "random"):
        fog = torch.full((4, 15), 0.3, requires_grad=True)
        sigma = torch.cat([fog, torch.zeros(4, 1)], dim=1)    # the last interval is endless: keep it empty
        if name == "white":
            pred, target = volume_render(sigma, rgb, t, rays_d, white_background=True)["rgb"], target_white
        else:
            background = torch.rand(4, 3, generator=torch.Generator().manual_seed(0))
            out = on_background(volume_render(sigma, rgb, t, rays_d, white_background=False), background)
            pred = out["rgb"]
            target = recomposite(target_white, torch.zeros(4), white_background=True, background=background)
        torch.mean((pred - target) ** 2).backward()
        grads[name] = fog.grad.abs().max().item()
    assert grads["white"] < 1e-7
    assert grads["random"] > 1e-3


def test_weights_hand_computed_two_samples():
    # alpha_0 = 1 - e^{-1 * 0.5}, alpha_1 = 1 (1e10 delta): w0 = alpha_0, w1 = (1 - alpha_0)(1 + ~1e-10)
    out = volume_render(torch.tensor([[1.0, 2.0]]), torch.zeros(1, 2, 3), torch.tensor([[0.0, 0.5]]),
                        torch.tensor([[1.0, 0.0, 0.0]]), white_background=False)
    a0 = 1 - math.exp(-0.5)
    assert out["weights"][0].tolist() == pytest.approx([a0, 1 - a0], rel=1e-6)


def test_weights_sum_at_most_one_and_nonnegative():
    g = torch.Generator().manual_seed(2)
    sigma = torch.rand(64, 32, generator=g) * 50
    t = torch.sort(torch.rand(64, 32, generator=g) * 4 + 2, dim=-1).values
    out = volume_render(sigma, torch.rand(64, 32, 3, generator=g), t, torch.randn(64, 3, generator=g),
                        white_background=False)
    assert (out["weights"] >= 0).all()
    assert (out["acc"] <= 1 + 1e-5).all()


def test_compositing_is_fp32_for_bf16_inputs():
    sigma = torch.ones(2, 4, dtype=torch.bfloat16)
    rgb = torch.full((2, 4, 3), 0.5, dtype=torch.bfloat16)
    t = torch.linspace(0, 1, 4).expand(2, 4).to(torch.bfloat16)
    out = volume_render(sigma, rgb, t, torch.ones(2, 3), white_background=True)
    assert all(v.dtype == torch.float32 for v in out.values())


# ---------------------------------------------------------------- samplers

def test_stratified_one_sample_per_bin_sorted():
    g = torch.Generator().manual_seed(3)
    r, s, near, far = 50, 16, 2.0, 6.0
    t = stratified_samples(torch.zeros(r, 3), torch.ones(r, 3), near, far, s, perturb=True, generator=g)
    assert t.shape == (r, s)
    width = (far - near) / s
    lower = near + width * torch.arange(s)
    assert ((t >= lower - 1e-6) & (t <= lower + width + 1e-6)).all()
    assert (t[:, 1:] > t[:, :-1]).all()
    # jitter is actually random: not the midpoints, and different per ray
    assert not torch.allclose(t, (lower + width / 2).expand(r, s))
    assert t[:, 0].std() > 0.05 * width


def test_stratified_midpoints_without_perturb_and_tensor_bounds():
    near = torch.tensor([1.0, 2.0])
    far = torch.tensor([[3.0], [6.0]])
    t = stratified_samples(torch.zeros(2, 3), torch.ones(2, 3), near, far, 4, perturb=False)
    expected = torch.tensor([[1.25, 1.75, 2.25, 2.75], [2.5, 3.5, 4.5, 5.5]])
    torch.testing.assert_close(t, expected)


def test_linspace_bins_follow_nerf_pytorch():
    # nerf-pytorch: z = linspace(near, far, N); perturbed: uniform in [lower, upper] with lower = [z0, mids],
    # upper = [mids, z_{N-1}], so the end bins are half as wide. Here near 2, far 6, N 5: z = 2, 3, 4, 5, 6.
    o, d = torch.zeros(3, 3), torch.ones(3, 3)
    t = stratified_samples(o, d, 2.0, 6.0, 5, perturb=False, bins="linspace")
    torch.testing.assert_close(t, torch.tensor([[2.0, 3.0, 4.0, 5.0, 6.0]]).expand(3, 5))
    g = torch.Generator().manual_seed(9)
    tp = stratified_samples(torch.zeros(2000, 3), torch.ones(2000, 3), 2.0, 6.0, 5, perturb=True, generator=g,
                            bins="linspace")
    lower = torch.tensor([2.0, 2.5, 3.5, 4.5, 5.5])
    upper = torch.tensor([2.5, 3.5, 4.5, 5.5, 6.0])
    assert ((tp >= lower) & (tp <= upper)).all()
    # uniform inside each bin: the mean sits at the bin centre, the extremes reach both edges
    torch.testing.assert_close(tp.mean(dim=0), (lower + upper) / 2, atol=0.02, rtol=0)
    assert ((tp.min(dim=0).values - lower).abs() < 0.01).all() and ((upper - tp.max(dim=0).values).abs() < 0.01).all()


def test_sample_pdf_one_hot_bin_keeps_samples_inside_it():
    bins = torch.linspace(0.0, 8.0, 9).expand(4, 9)
    weights = torch.zeros(4, 8)
    weights[:, 5] = 1.0                                     # all mass in [5, 6]
    g = torch.Generator().manual_seed(4)
    s = sample_pdf(bins, weights, 200, deterministic=False, generator=g)
    assert ((s >= 5.0) & (s <= 6.0)).all()
    # deterministic u = linspace(0, 1): the interior u land in the bin; u = 0 and 1 map to the outer edges
    sd = sample_pdf(bins, weights, 64, deterministic=True)
    assert ((sd[:, 1:-1] >= 5.0) & (sd[:, 1:-1] <= 6.0)).all()


def test_hierarchical_one_bin_puts_fine_samples_in_that_bin():
    t_coarse = torch.linspace(0.0, 9.0, 10).expand(3, 10).contiguous()   # mids at 0.5, 1.5, ..., 8.5
    w = torch.zeros(3, 10)
    w[:, 4] = 1.0                       # w[1:-1][3] -> pdf bin [mids[3], mids[4]] = [3.5, 4.5]
    g = torch.Generator().manual_seed(5)
    t_all = hierarchical_samples(t_coarse, w, 100, deterministic=False, generator=g)
    assert t_all.shape == (3, 110)
    assert (t_all[:, 1:] >= t_all[:, :-1]).all()
    # remove the coarse t (one copy each) and check what is left
    for row in t_all:
        rest = row.tolist()
        for v in t_coarse[0].tolist():
            rest.remove(min(rest, key=lambda r: abs(r - v)))
        assert all(3.5 <= v <= 4.5 for v in rest)


def test_importance_samples_follow_weights_chi_square():
    weights = torch.tensor([[1.0, 4.0, 0.0, 2.0, 8.0, 1.0, 0.5, 3.5]])
    bins = torch.tensor([[0.0, 0.5, 1.0, 2.0, 2.2, 3.0, 4.0, 4.5, 6.0]])   # uneven widths on purpose
    n = 20000
    g = torch.Generator().manual_seed(6)
    s = sample_pdf(bins, weights, n, deterministic=False, generator=g)[0]
    counts = torch.histc(s, bins=1, min=0, max=6)  # sanity: all inside
    assert counts.item() == n
    idx = torch.bucketize(s, bins[0, 1:-1], right=True)
    observed = torch.bincount(idx, minlength=8).double()
    p = (weights[0].double() + 1e-5) / (weights[0].double() + 1e-5).sum()
    expected = n * p
    keep = expected > 5                                      # chi-square needs E >= 5; bin 2 has E ~ 0.01
    assert observed[~keep].sum() <= 3
    stat = (((observed[keep] - expected[keep]) ** 2) / expected[keep]).sum().item()
    dof = int(keep.sum()) - 1                                # 7 bins -> 6 dof
    assert dof == 6
    # chi2(6) 0.999 quantile = 22.458 (tables); a uniform-in-t sampler gives a statistic in the thousands
    assert stat < 22.458, f"chi-square {stat:.2f} with {dof} dof"
    # within each bin the samples are uniform: mean position ~ bin centre for the heaviest bin [2.2, 3.0]
    in_bin = s[idx == 4]
    assert in_bin.mean().item() == pytest.approx(2.6, abs=0.01)


def test_deterministic_sample_pdf_sorted_and_in_range():
    g = torch.Generator().manual_seed(7)
    bins = torch.sort(torch.rand(10, 17, generator=g) * 4 + 2, dim=-1).values
    weights = torch.rand(10, 16, generator=g)
    s = sample_pdf(bins, weights, 33, deterministic=True)
    assert s.shape == (10, 33)
    assert (s[:, 1:] >= s[:, :-1]).all()
    assert (s >= bins[:, :1]).all() and (s <= bins[:, -1:]).all()
    torch.testing.assert_close(s[:, 0], bins[:, 0])
    torch.testing.assert_close(s[:, -1], bins[:, -1])


# ---------------------------------------------------------------- render_rays / render_image

class _ConstantSlabField:
    """Density 2 inside the unit ball, 0 outside; colour depends on the time (for the plumbing)."""
    uses_directions = False
    uses_time = True

    def __call__(self, x, d, t):
        sigma = 2.0 * (x.norm(dim=-1) < 1.0).float()
        return t.expand(-1, 3).clone(), sigma


def test_render_rays_through_a_ball_matches_closed_form():
    # rays along +z through the ball centre from z = -3, |d| = 0.5 (unnormalised): chord length 2 world units
    r = 8
    rays_o = torch.tensor([[0.0, 0.0, -3.0]]).expand(r, 3)
    rays_d = torch.tensor([[0.0, 0.0, 0.5]]).expand(r, 3)
    times = torch.linspace(0.1, 0.8, r)[:, None]
    out = render_rays(rays_o, rays_d, near=0.0, far=12.0, coarse=_ConstantSlabField(), times=times,
                      n_coarse=1200, n_fine=64, perturb=False, white_background=False, return_samples=True)
    expected_acc = 1 - math.exp(-2.0 * 2.0)
    for key in ("coarse", "fine"):
        assert out[key]["acc"].tolist() == pytest.approx([expected_acc] * r, abs=5e-3)
        assert out[key]["rgb"][:, 0].tolist() == pytest.approx((times[:, 0] * expected_acc).tolist(), abs=5e-3)
    assert out["fine"]["t"].shape == (r, 1264)
    assert out["fine"]["points"].shape == (r, 1264, 3)
    # fine samples concentrate where the weights are: t in [4, 8] (z in [-1, 1])
    t_f = out["fine"]["t"]
    assert ((t_f >= 3.9) & (t_f <= 8.1)).sum(dim=-1).min() >= 0.33 * 1200 + 60


def test_render_image_chunks_match_one_batch():
    field = _ConstantSlabField()
    g = torch.Generator().manual_seed(8)
    rays_o = torch.randn(5, 7, 3, generator=g) * 0.2 + torch.tensor([0.0, 0.0, -3.0])
    rays_d = torch.tensor([0.0, 0.0, 1.0]) + 0.1 * torch.randn(5, 7, 3, generator=g)
    img = render_image(rays_o, rays_d, near=1.0, far=5.0, coarse=field, times=0.5, n_coarse=32, n_fine=16, chunk=6)
    ref = render_rays(rays_o.reshape(-1, 3), rays_d.reshape(-1, 3), near=1.0, far=5.0, coarse=field,
                      times=torch.full((35, 1), 0.5), n_coarse=32, n_fine=16, perturb=False)
    assert img["rgb"].shape == (5, 7, 3) and img["depth"].shape == (5, 7) and img["acc"].shape == (5, 7)
    torch.testing.assert_close(img["rgb"].reshape(-1, 3), ref["fine"]["rgb"])
    torch.testing.assert_close(img["depth"].reshape(-1), ref["fine"]["depth"])
    assert not img["rgb"].requires_grad


def test_render_without_autograd_queries_the_field_in_bounded_slices(monkeypatch):
    from nerfpipe.nerf.render import batching
    monkeypatch.setattr(batching, "MAX_QUERY_ROWS", 512)
    g = torch.Generator().manual_seed(9)
    rays_o = torch.randn(20, 20, 3, generator=g) * 0.2 + torch.tensor([0.0, 0.0, -3.0])
    rays_d = torch.tensor([0.0, 0.0, 1.0]) + 0.1 * torch.randn(20, 20, 3, generator=g)
    sliced = RecordingField(_ConstantSlabField())
    img = render_image(rays_o, rays_d, near=1.0, far=5.0, coarse=sliced, times=0.5, n_coarse=32, n_fine=16,
                       chunk=400)
    assert max(sliced.calls) == 512                       # 400 rays x 32 (then 48) points, 512 at a time
    assert sum(sliced.calls) == 400 * (32 + 48)
    whole = RecordingField(_ConstantSlabField())                              # with autograd (training): one call per pass
    ref = render_rays(rays_o.reshape(-1, 3), rays_d.reshape(-1, 3), near=1.0, far=5.0, coarse=whole,
                      times=torch.full((400, 1), 0.5), n_coarse=32, n_fine=16, perturb=False)
    assert whole.calls == [400 * 32, 400 * 48]
    torch.testing.assert_close(img["rgb"].reshape(-1, 3), ref["fine"]["rgb"])
    torch.testing.assert_close(img["depth"].reshape(-1), ref["fine"]["depth"])


# ---------------------------------------------------------------- error messages

def test_rays_d_with_last_dim_two_is_rejected():
    with pytest.raises(ValueError, match=r"rays_d: expected last dimension 3, got shape \(4, 2\)"):
        render_rays(torch.zeros(4, 3), torch.zeros(4, 2), near=2.0, far=6.0, coarse=_ConstantSlabField(),
                    times=torch.zeros(4, 1), n_coarse=8)


def test_missing_times_for_a_time_field_is_rejected():
    with pytest.raises(ValueError, match="uses time"):
        render_rays(torch.zeros(4, 3), torch.ones(4, 3), near=2.0, far=6.0, coarse=_ConstantSlabField(), n_coarse=8)


def test_bins_and_weights_mismatch_is_rejected():
    with pytest.raises(ValueError, match=r"bins \(R, B\+1\) and weights \(R, B\).*\(2, 5\).*\(2, 5\)"):
        sample_pdf(torch.zeros(2, 5), torch.zeros(2, 5), 4, deterministic=True)


def test_volume_render_shape_mismatch_is_rejected():
    with pytest.raises(ValueError, match=r"rgb has shape \(2, 3, 3\) but sigma has shape \(2, 4\)"):
        volume_render(torch.zeros(2, 4), torch.zeros(2, 3, 3), torch.zeros(2, 4), torch.ones(2, 3),
                      white_background=False)
    with pytest.raises(ValueError, match=r"rays_d has 3 rays but sigma has 2"):
        volume_render(torch.zeros(2, 4), torch.zeros(2, 4, 3), torch.zeros(2, 4), torch.ones(3, 3),
                      white_background=False)
    with pytest.raises(TypeError, match="sigma: expected a floating-point tensor"):
        volume_render(torch.zeros(2, 4, dtype=torch.long), torch.zeros(2, 4, 3), torch.zeros(2, 4),
                      torch.ones(2, 3), white_background=False)


def test_speed_options_change_the_code_path_not_the_result():
    # nerfpipe.nerf.model.SpeedOptions: padded batches, in-place ReLU, density-only grid updates; chosen at build time
    from nerfpipe.config.nerf import FieldConfig
    from nerfpipe.nerf.model import SpeedOptions, build_model
    cfg = FieldConfig(field="dnerf", depth=2, width=16, skips=(), time_freqs=4, deform_depth=2, deform_width=16,
                      deform_skips=(), deform_l1=0.0, deform_head_init="uniform", point_sampler="occupancy",
                      n_coarse=24, grid_resolution=8)
    outs = []
    for speed in (SpeedOptions(), SpeedOptions(pad_batches=False, inplace_relu=False, density_only_updates=False)):
        torch.manual_seed(0)
        model = build_model(cfg, torch.device("cpu"), speed)
        gen = torch.Generator().manual_seed(1)
        model.grid.update(model.density_fn(gen), gen)
        o = torch.tensor([[0.0, -3.0, 0.2]]).repeat(40, 1)
        d = torch.nn.functional.normalize(torch.randn(40, 3, generator=torch.Generator().manual_seed(2)) * 0.2
                                          + torch.tensor([0.0, 1.0, 0.0]), dim=-1)
        out = model.render_rays(o, d, near=0.5, far=6.0, times=torch.full((40, 1), 0.3), perturb=False,
                                white_background=True, precision="fp32")
        outs.append((model.grid.occupied_fraction, out["coarse"]["rgb"], out["coarse"]["samples_per_ray"]))
    (frac_a, rgb_a, n_a), (frac_b, rgb_b, n_b) = outs
    assert frac_a == frac_b and torch.equal(n_a, n_b) and n_a.sum() > 0
    assert torch.allclose(rgb_a, rgb_b, atol=1e-6)


@pytest.mark.parametrize("kind", ["nerf5d", "planes", "dnerf", "kplanes"])
def test_early_termination_moves_no_pixel_by_more_than_its_bound_and_skips_hidden_samples(kind):
    # an opaque field (density bias raised): rays stop within a few samples, so most kept samples are hidden
    from nerfpipe.nerf.fields import make_field
    from nerfpipe.nerf.render import OccupancyGrid, render_image
    from nerfpipe.nerf.render import renderer as renderer_mod
    torch.manual_seed(0)
    kw = {"nerf5d": dict(depth=2, width=16, skips=()),
          "planes": dict(resolutions=(4, 8), channels=4, depth=1, width=16),
          "dnerf": dict(depth=2, width=16, skips=(), time_freqs=4, deform_depth=2, deform_width=16, deform_skips=()),
          "kplanes": dict(resolutions=(4, 8), time_resolution=4, channels=4, depth=1, width=16)}[kind]
    field = make_field(kind, **kw).eval()
    with torch.no_grad():
        head = field.canonical.sigma_head if kind == "dnerf" else getattr(field, "sigma_head", None)
        if head is not None:
            head.bias.fill_(40.0)
        else:
            field.density_net.head.bias[0] = 6.0
    grid = OccupancyGrid(1.5, 8, 0.01, 0.8, 1.0)          # every cell occupied: all 48 samples in the box are kept
    o = torch.tensor([0.0, -4.0, 0.0]).expand(6, 7, 3).clone()
    d = torch.nn.functional.normalize(torch.randn(6, 7, 3, generator=torch.Generator().manual_seed(1)) * 0.2
                                      + torch.tensor([0.0, 1.0, 0.0]), dim=-1)
    times = 0.4 if field.uses_time else None
    common = dict(near=0.5, far=8.0, coarse=field, times=times, n_coarse=48, white_background=True, grid=grid,
                  chunk=16)
    calls = []
    real = renderer_mod._visible_query

    def counting(*args, **kwargs):
        rgb, sigma, coloured = real(*args, **kwargs)
        calls.append((sigma.shape[0], coloured))
        return rgb, sigma, coloured

    renderer_mod._visible_query = counting
    try:
        fast = render_image(o, d, early_stop=True, **common)
    finally:
        renderer_mod._visible_query = real
    full = render_image(o, d, early_stop=False, **common)
    assert torch.equal(fast["acc"], full["acc"]) and torch.equal(fast["depth"], full["depth"])   # density exact
    assert (fast["rgb"] - full["rgb"]).abs().max() < 48 * renderer_mod.VISIBLE_WEIGHT
    kept, coloured = sum(c[0] for c in calls), sum(c[1] for c in calls)
    assert kept > 0 and coloured < 0.5 * kept            # hidden samples got no colour query

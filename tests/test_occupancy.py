"""Occupancy-grid sampling: ray/box intersection by hand, closed-form opacity through the box, that skipping empty
cells changes nothing where the density is zero, grid estimates of an analytic ball, and resumable training."""
import math

import pytest
import torch

from nerfpipe.config.nerf import FieldConfig, NeRFTrainConfig
from nerfpipe.core.params import ConfigError, build
from nerfpipe.data.loader import load_scene
from nerfpipe.data.models import load_model
from nerfpipe.nerf.render import OccupancyGrid, grid_density_fn, occupancy_samples, ray_aabb, render_image, render_rays
from nerfpipe.training.trainer import train_nerf
from tests.conftest import RecordingField
from tests.resume_utils import full_and_resumed

CPU = torch.device("cpu")


def test_ray_box_intersection_by_hand():
    o = torch.tensor([[3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [3.0, 3.0, 0.0], [3.0, 0.5, 0.5], [3.0, 0.0, 0.0],
                      [2.0, 2.0, 2.0]])
    d = torch.tensor([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [1.0, 0.0, 0.0],
                      [-1.0, -1.0, -1.0]])
    t_in, t_out, hit = ray_aabb(o, d, 1.0)
    assert hit.tolist() == [True, True, False, True, False, True]
    # x = 3 - t crosses x = 1 at t = 2 and x = -1 at t = 4; from the centre the ray leaves at y = 1 (t = 1);
    # |d| = 2 halves the parameters; the diagonal ray from (2, 2, 2) enters at the corner t = 1, leaves at t = 3
    assert t_in[[0, 1, 3, 5]].tolist() == pytest.approx([2.0, 0.0, 1.0, 1.0])
    assert t_out[[0, 1, 3, 5]].tolist() == pytest.approx([4.0, 1.0, 2.0, 3.0])


class _UniformBox:
    """Density ``sigma`` and colour (0.2, 0.4, 0.6) everywhere; records how many points it was asked about."""
    uses_directions = True
    uses_time = False

    def __init__(self, sigma=0.7):
        self.sigma, self.calls = sigma, []

    def __call__(self, x, d, t):
        self.calls.append(x.shape[0])
        rgb = torch.tensor([0.2, 0.4, 0.6]).expand(x.shape[0], 3)
        return rgb, torch.full((x.shape[0],), self.sigma)


def test_full_grid_opacity_matches_chord_length():
    # Through [-1, 1]^3 along x the chord is 2 world units (with |d| = 2 in ray units it is still 2 in the world)
    rays_o = torch.tensor([[3.0, 0.2, -0.4], [0.0, 0.0, 4.0], [3.0, 0.9, 0.9]])
    rays_d = torch.tensor([[-2.0, 0.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
    grid = OccupancyGrid(bound=1.0, resolution=8)
    field = _UniformBox(0.7)
    out = render_rays(rays_o, rays_d, near=0.5, far=10.0, coarse=field, n_coarse=16, perturb=True, grid=grid,
                      generator=torch.Generator().manual_seed(0))["coarse"]
    acc = 1 - math.exp(-0.7 * 2.0)
    assert out["acc"].tolist() == pytest.approx([acc] * 3, abs=1e-5)
    expected_rgb = torch.tensor([0.2, 0.4, 0.6]) * acc + (1 - acc)     # white background
    torch.testing.assert_close(out["rgb"], expected_rgb.expand(3, 3), atol=1e-5, rtol=0)
    assert out["samples_per_ray"].tolist() == [16, 16, 16]


def test_near_far_clip_the_box_chord():
    # The camera sits inside the box at x = 0.5 looking along -x: samples only over [near, exit] = [0.25, 1.5]
    rays_o, rays_d = torch.tensor([[0.5, 0.0, 0.0]]), torch.tensor([[-1.0, 0.0, 0.0]])
    grid = OccupancyGrid(bound=1.0, resolution=4)
    t, delta, keep = occupancy_samples(rays_o, rays_d, 0.25, 6.0, grid, 5, perturb=False)
    assert t[0].tolist() == pytest.approx([0.375, 0.625, 0.875, 1.125, 1.375])
    assert delta.item() == pytest.approx(0.25) and keep.all()


def test_empty_grid_renders_background_without_querying():
    grid = OccupancyGrid(bound=1.0, resolution=4)
    grid.occupied.zero_()
    field = _UniformBox()
    out = render_rays(torch.tensor([[3.0, 0.0, 0.0]]), torch.tensor([[-1.0, 0.0, 0.0]]), near=0.0, far=6.0,
                      coarse=field, n_coarse=8, grid=grid)["coarse"]
    assert out["acc"].item() == 0.0 and out["rgb"].tolist() == [[1.0, 1.0, 1.0]]
    assert field.calls == [0]


class _Ball:
    """Density 5 inside a ball of radius 0.5 about (0.2, 0, 0), else 0; colour varies with position."""
    uses_directions = False
    uses_time = False

    def __call__(self, x, d, t):
        inside = (x - torch.tensor([0.2, 0.0, 0.0])).norm(dim=-1) < 0.5
        return torch.sigmoid(x), 5.0 * inside.float()


def test_grid_update_finds_an_analytic_ball():
    grid = OccupancyGrid(bound=1.0, resolution=16, threshold=0.01)
    frac = grid.update(grid_density_fn(_Ball(), uses_time=False, generator=torch.Generator().manual_seed(1)))
    dist = (grid.cell_centres() - torch.tensor([0.2, 0.0, 0.0])).norm(dim=-1)
    half_diagonal = math.sqrt(3) * grid.cell_size / 2
    assert grid.occupied[dist < 0.5 - half_diagonal].all()          # whole cell inside the ball
    assert not grid.occupied[dist > 0.5 + half_diagonal].any()      # whole cell outside
    ball_fraction = (4 / 3 * math.pi * 0.5 ** 3) / 8.0
    assert 0.5 * ball_fraction < frac < 2.0 * ball_fraction


def test_skipping_empty_cells_changes_nothing():
    # Samples in empty cells have zero density, so dropping them must give the same image as querying all of them.
    g = torch.Generator().manual_seed(3)
    rays_o = torch.tensor([3.0, 0.0, 0.0]) + 0.3 * torch.randn(64, 3, generator=g)
    rays_d = torch.tensor([-1.0, 0.0, 0.0]) + 0.2 * torch.randn(64, 3, generator=g)
    full = OccupancyGrid(bound=1.0, resolution=16)
    pruned = OccupancyGrid(bound=1.0, resolution=16)
    dist = (pruned.cell_centres() - torch.tensor([0.2, 0.0, 0.0])).norm(dim=-1)
    pruned.occupied.copy_(dist < 0.5 + math.sqrt(3) * pruned.cell_size / 2)    # every cell the ball touches
    assert pruned.occupied_fraction < 0.2
    kw = dict(near=1.0, far=5.0, coarse=_Ball(), n_coarse=64, perturb=False)
    a = render_rays(rays_o, rays_d, grid=full, **kw)["coarse"]
    b = render_rays(rays_o, rays_d, grid=pruned, **kw)["coarse"]
    torch.testing.assert_close(a["rgb"], b["rgb"], atol=1e-6, rtol=0)
    assert (a["acc"] > 0.5).sum() >= 10                                  # many rays do cross the ball
    assert b["samples_per_ray"].sum() < 0.5 * a["samples_per_ray"].sum()


def test_grid_pass_values_and_gradients_match_a_dense_masked_reference():
    # Reference without the renderer's kept-sample gather/scatter: query the field at every sample, zero the
    # samples the grid drops, composite densely. Colour, depth and every parameter's gradient must agree.
    from nerfpipe.nerf.fields import NeRFField
    from nerfpipe.nerf.render.volume import volume_render
    torch.manual_seed(0)
    field = NeRFField(depth=2, width=16, skips=(), xyz_freqs=2, dir_freqs=1)
    g = torch.Generator().manual_seed(5)
    rays_o = torch.tensor([3.0, 0.0, 0.0]) + 0.3 * torch.randn(32, 3, generator=g)
    rays_d = torch.tensor([-1.0, 0.0, 0.0]) + 0.2 * torch.randn(32, 3, generator=g)
    grid = OccupancyGrid(bound=1.0, resolution=8)
    grid.occupied.copy_(torch.rand(8, 8, 8, generator=g) < 0.3)
    out = render_rays(rays_o, rays_d, near=1.0, far=5.0, coarse=field, n_coarse=24, perturb=False, grid=grid,
                      return_samples=True)["coarse"]
    (out["rgb"].sum() + 0.1 * out["depth"].sum()).backward()
    grads = [p.grad.clone() for p in field.parameters()]
    field.zero_grad()

    t, delta, keep = occupancy_samples(rays_o, rays_d, 1.0, 5.0, grid, 24, perturb=False)
    assert 0 < keep.sum() < keep.numel()                                   # some samples dropped, some kept
    points = rays_o[:, None, :] + t[..., None] * rays_d[:, None, :]
    dirs = (rays_d / rays_d.norm(dim=-1, keepdim=True))[:, None, :].expand_as(points)
    rgb, sigma = field(points, dirs)
    sigma, rgb = torch.where(keep, sigma, 0.0), torch.where(keep[..., None], rgb, 0.0)
    ref = volume_render(sigma, rgb, t, rays_d, white_background=True, deltas=delta)
    (ref["rgb"].sum() + 0.1 * ref["depth"].sum()).backward()
    torch.testing.assert_close(out["rgb"], ref["rgb"], atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(out["depth"], ref["depth"], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(out["points"], points)
    for (name, p), grad in zip(field.named_parameters(), grads):
        torch.testing.assert_close(grad, p.grad, atol=1e-6, rtol=1e-4, msg=lambda m, n=name: f"{n}: {m}")
    assert any(grad.abs().sum() > 0 for grad in grads)


def test_a_dense_grid_renders_in_bounded_padded_slices(monkeypatch):
    # A full grid keeps every sample: without autograd the field sees at most MAX_QUERY_ROWS (padded) points a call.
    from nerfpipe.nerf.render import batching
    g = torch.Generator().manual_seed(4)
    rays_o = (torch.tensor([3.0, 0.0, 0.0]) + 0.3 * torch.randn(16, 16, 3, generator=g))
    rays_d = (torch.tensor([-1.0, 0.0, 0.0]) + 0.2 * torch.randn(16, 16, 3, generator=g))
    kw = dict(near=1.0, far=5.0, n_coarse=64, chunk=256, grid=OccupancyGrid(bound=1.0, resolution=16))
    whole = RecordingField(_Ball())
    ref = render_image(rays_o, rays_d, coarse=whole, **kw)
    monkeypatch.setattr(batching, "MAX_QUERY_ROWS", 1024)
    sliced = RecordingField(_Ball())
    img = render_image(rays_o, rays_d, coarse=sliced, **kw)
    assert max(whole.calls) > 4096 and max(sliced.calls) == 1024
    torch.testing.assert_close(img["rgb"], ref["rgb"], atol=1e-6, rtol=0)
    torch.testing.assert_close(img["acc"], ref["acc"], atol=1e-6, rtol=0)


def test_occupancy_config_rejects_a_fine_pass():
    with pytest.raises(ConfigError, match=r"v\.point_sampler: 'occupancy' replaces the hierarchical pass; set n_fine: 0"):
        build(FieldConfig, {"point_sampler": "occupancy", "n_fine": 16}, "v")
    with pytest.raises(ConfigError, match=r"v\.point_sampler: got 'grid', allowed: 'hierarchical', 'occupancy'"):
        build(FieldConfig, {"point_sampler": "grid"}, "v")


def test_occupancy_training_resumes_with_its_grid(tiny_static_scene, tmp_path, monkeypatch):
    train, val = load_scene(tiny_static_scene, "train"), load_scene(tiny_static_scene, "val")
    field = FieldConfig(field="nerf5d", depth=2, width=32, skips=(), n_coarse=24, n_fine=0,
                        point_sampler="occupancy", grid_resolution=16)
    cfg = NeRFTrainConfig(steps=16, batch_rays=64, precision="fp32", checkpoint_every=4, eval_every=8,
                          grid_update_every=3)
    full_and_resumed(field, cfg, train, val, tmp_path, monkeypatch, stop_after=8)
    a, _ = load_model(tmp_path / "full", CPU)
    b, _ = load_model(tmp_path / "killed", CPU)
    assert a.grid.updates.item() == 5               # updates before steps 3, 6, 9, 12, 15
    assert torch.equal(a.grid.occupied, b.grid.occupied)
    assert torch.equal(a.grid.density, b.grid.density)
    assert all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters()))


class _Zero:
    """Density zero everywhere for the first ``dead`` calls, then a ball: a field whose ReLU density is dead early."""
    uses_directions = False
    uses_time = False

    def __init__(self, dead):
        self.dead, self.calls = dead, 0

    def __call__(self, x, d, t):
        self.calls += 1
        ball = 5.0 * ((x - torch.tensor([0.2, 0.0, 0.0])).norm(dim=-1) < 0.5).float()
        return torch.sigmoid(x), ball if self.calls > self.dead else torch.zeros(x.shape[0])


def test_a_grid_never_empties_for_good():
    # all-zero estimates would leave no occupied cell, no sample would reach the network, and nothing could
    # re-occupy a cell: the update keeps the grid full instead and counts the fallback
    grid = OccupancyGrid(bound=1.0, resolution=16, threshold=0.01)
    field = _Zero(dead=2)
    fn = grid_density_fn(field, uses_time=False, generator=torch.Generator().manual_seed(0))
    for _ in range(2):
        assert grid.update(fn, chunk=1 << 20) == 1.0
    assert int(grid.fallbacks) == 2
    assert grid.update(fn, chunk=1 << 20) < 0.2          # once there is density, the grid prunes again
    assert int(grid.fallbacks) == 2


def test_a_dead_density_field_trains_on_a_full_grid_and_the_summary_says_so(tiny_static_scene, tmp_path,
                                                                           monkeypatch):
    train, val = load_scene(tiny_static_scene, "train"), load_scene(tiny_static_scene, "val")
    field = FieldConfig(field="nerf5d", depth=2, width=16, skips=(), n_coarse=16, n_fine=0,
                        point_sampler="occupancy", grid_resolution=8)
    cfg = NeRFTrainConfig(steps=8, batch_rays=32, precision="fp32", grid_update_every=2, eval_every=100)
    import nerfpipe.nerf.model as model_mod
    real_build = model_mod.build_model

    def dead_build(cfg_, device, speed=model_mod.SpeedOptions()):
        m = real_build(cfg_, device, speed)
        with torch.no_grad():
            m.coarse.sigma_head.bias.fill_(-1e3)            # ReLU(sigma) == 0 everywhere, as a dead density
        return m

    import nerfpipe.training.trainer as train_mod
    monkeypatch.setattr(train_mod, "build_model", dead_build)
    summary = train_nerf(field, cfg, train, val, tmp_path, seed=0, device=CPU, progress=False)
    assert summary.grid_fallbacks == 3                       # updates before steps 2, 4, 6
    assert summary.occupied_fraction == 1.0 and summary.final_val_opacity == 0.0

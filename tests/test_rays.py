from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from nerfpipe.nerf.cameras import focal_from_camera_angle, get_rays, get_rays_np, project_points


def _c2w_looking_at_origin(eye) -> torch.Tensor:
    """Hand-built OpenGL camera (looks down -z, up +z world) at ``eye``, written out from the definition."""
    eye = np.asarray(eye, dtype=np.float64)
    back = eye / np.linalg.norm(eye)
    right = np.array([-back[1], back[0], 0.0]) / math.hypot(back[0], back[1])  # up x back, up = +z
    up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, back, eye
    return torch.tensor(m, dtype=torch.float32)


def test_focal_matches_dataset_readme():
    # the dataset README: 555.56 px at 400 wide, 1111.11 px at 800 wide
    assert focal_from_camera_angle(400, 0.6911112070083618) == pytest.approx(555.5555, abs=0.01)
    assert focal_from_camera_angle(800, 0.6911112070083618) == pytest.approx(1111.111, abs=0.01)
    with pytest.raises(ValueError, match="camera_angle_x"):
        focal_from_camera_angle(100, 0.0)


def test_pixel_directions_by_hand():
    # W=4, H=2, focal 2, identity pose: pixel (col 0, row 0) -> ((0-2)/2, -(0-1)/2, -1) = (-1, 0.5, -1)
    o, d = get_rays(2, 4, 2.0, torch.eye(4))
    assert o.shape == (2, 4, 3) and d.shape == (2, 4, 3)
    assert torch.allclose(d[0, 0], torch.tensor([-1.0, 0.5, -1.0]))
    assert torch.allclose(d[1, 3], torch.tensor([0.5, 0.0, -1.0]))   # col 3, row 1
    assert torch.all(d[..., 2] == -1.0)                                # not normalised


def test_ray_origins_equal_camera_centre_and_3x4_accepted():
    c2w = _c2w_looking_at_origin((1.0, -3.0, 2.0))
    o, d = get_rays(5, 7, 6.0, c2w)
    assert torch.allclose(o, torch.tensor([1.0, -3.0, 2.0]).expand(5, 7, 3))
    o3, d3 = get_rays(5, 7, 6.0, c2w[:3])
    assert torch.equal(o3, o) and torch.equal(d3, d)


def test_centre_ray_passes_through_origin():
    for eye in [(0.0, -4.0, 0.5), (2.0, 2.5, 2.1), (-3.0, 0.4, 2.6)]:
        c2w = _c2w_looking_at_origin(eye)
        H, W = 10, 12
        o, d = get_rays(H, W, 15.0, c2w)
        oc, dc = o[H // 2, W // 2].double(), d[H // 2, W // 2].double()   # pixel (W/2, H/2) is the axis
        s = -(oc @ dc) / (dc @ dc)
        assert torch.linalg.norm(oc + s * dc) < 1e-5
        assert s > 0


def test_projection_lands_on_pixel_whose_ray_passes_through_point():
    c2w = _c2w_looking_at_origin((2.0, -3.0, 1.5))
    H, W, f = 20, 30, 25.0
    o, d = get_rays(H, W, f, c2w)
    for (j, i), s in [((3, 4), 2.7), ((10, 15), 4.0), ((19, 29), 3.3)]:
        p = o[j, i] + s * d[j, i]
        pix, depth = project_points(p[None], H, W, f, c2w, return_depth=True)
        assert torch.allclose(pix[0], torch.tensor([float(i), float(j)]), atol=1e-3)
        assert depth[0].item() == pytest.approx(s, rel=1e-4)   # t is depth along the axis: d_z = -1 in camera


def test_numpy_twin_matches_and_shifts():
    c2w = _c2w_looking_at_origin((0.5, 3.0, 2.0))
    o, d = get_rays(6, 8, 9.0, c2w)
    on, dn = get_rays_np(6, 8, 9.0, c2w.double().numpy())
    assert np.allclose(on, o.numpy(), atol=1e-6) and np.allclose(dn, d.numpy(), atol=1e-6)
    _, d_shift = get_rays_np(6, 8, 9.0, np.eye(4), dx=0.5)
    _, d0 = get_rays_np(6, 8, 9.0, np.eye(4))
    assert np.allclose(d_shift[..., 0] - d0[..., 0], 0.5 / 9.0)


def test_shape_checks():
    with pytest.raises(ValueError, match=r"c2w: expected shape \(3, 4\) or \(4, 4\)"):
        get_rays(4, 4, 2.0, torch.eye(3))
    with pytest.raises(TypeError, match="c2w: expected a torch.Tensor"):
        get_rays(4, 4, 2.0, np.eye(4))
    with pytest.raises(ValueError, match="points: expected last dimension 3"):
        project_points(torch.zeros(5, 2), 4, 4, 2.0, torch.eye(4))
    with pytest.raises(ValueError, match="focal"):
        get_rays(4, 4, 0.0, torch.eye(4))

import math

import pytest
import torch

from nerfpipe.nerf.encoding import REFERENCE_BASE, PositionalEncoding, encoded_dim, positional_encoding
from nerfpipe.nerf.fields import NeRFField
from nerfpipe.nerf.mlp import MLP


def test_dims_match_report_counts():
    # the report counts 60 = 3*2*10 dims for xyz and 24 = 3*2*4 for directions (identity term dropped)
    assert encoded_dim(3, 10, include_input=False) == 60
    assert encoded_dim(3, 4, include_input=False) == 24
    assert positional_encoding(torch.zeros(5, 3), 10, include_input=False).shape == (5, 60)
    assert positional_encoding(torch.zeros(5, 3), 10).shape == (5, 63)
    assert positional_encoding(torch.zeros(7, 2, 3), 4).shape == (7, 2, 27)


def test_values_at_known_points():
    # x = 0.25: sin(pi/4), cos(pi/4), sin(pi/2), cos(pi/2), sin(pi), cos(pi)
    x = torch.tensor([[0.25]])
    got = positional_encoding(x, 3)[0].tolist()
    r = math.sqrt(0.5)
    expected = [0.25, r, r, 1.0, 0.0, 0.0, -1.0]
    assert got == pytest.approx(expected, abs=1e-6)


def test_reference_code_base_has_no_pi():
    # nerf-pytorch / D-NeRF code: sin(2^k x) on raw coordinates; x = pi/4: sin(pi/4), cos(pi/4), sin(pi/2), cos(pi/2)
    x = torch.tensor([[math.pi / 4]])
    r = math.sqrt(0.5)
    assert positional_encoding(x, 2, include_input=False, base=REFERENCE_BASE)[0].tolist() == pytest.approx(
        [r, r, 1.0, 0.0], abs=1e-6)
    field = NeRFField(depth=1, width=8, skips=(), xyz_freqs=3, dir_freqs=1)
    assert field.xyz_enc.base == REFERENCE_BASE and field.dir_enc.base == REFERENCE_BASE
    with pytest.raises(ValueError, match="base must be > 0"):
        positional_encoding(x, 2, base=0.0)


def test_frequency_blocks_are_per_dimension():
    x = torch.tensor([[0.5, 1.0]])
    enc = positional_encoding(x, 1, include_input=False)[0].tolist()
    # block k=0: [sin(pi*0.5), sin(pi*1.0), cos(pi*0.5), cos(pi*1.0)]
    assert enc == pytest.approx([1.0, 0.0, 0.0, -1.0], abs=1e-6)


def test_no_pe_module_passes_input_through():
    enc = PositionalEncoding(3, None)
    x = torch.randn(4, 3)
    assert enc.out_dim == 3 and torch.equal(enc(x), x)


def test_bad_input_messages():
    with pytest.raises(ValueError, match="last dimension 3"):
        PositionalEncoding(3, 4)(torch.zeros(2, 2))
    with pytest.raises(TypeError, match="floating-point"):
        positional_encoding(torch.zeros(2, 3, dtype=torch.long), 4)
    with pytest.raises(ValueError, match="num_freqs"):
        positional_encoding(torch.zeros(2, 3), -1)


def test_skip_joins_the_input_after_the_named_layer_as_nerf_pytorch():
    # nerf-pytorch: for i, l in enumerate(pts_linears): h = relu(l(h)); if i in skips: h = cat([input_pts, h]).
    # So skips=(4,) in an 8-layer trunk gives the SIXTH linear layer in_features = width + in_dim.
    mlp = MLP(63, None, depth=8, width=256, skips=(4,))
    assert [layer.in_features for layer in mlp.layers] == [63, 256, 256, 256, 256, 256 + 63, 256, 256]
    with pytest.raises(ValueError, match="skip indices must lie in 0..6"):
        MLP(63, None, depth=8, width=256, skips=(7,))   # no layer after the last one


def test_skip_forward_matches_a_hand_written_network():
    torch.manual_seed(0)
    mlp = MLP(5, 3, depth=3, width=4, skips=(1,), skip_dim=2)
    x = torch.randn(6, 5)
    L = mlp.layers
    h = torch.relu(x @ L[0].weight.T + L[0].bias)
    h = torch.relu(h @ L[1].weight.T + L[1].bias)
    h = torch.cat([x[:, :2], h], dim=-1)                          # only the first skip_dim inputs rejoin
    h = torch.relu(h @ L[2].weight.T + L[2].bias)
    expected = h @ mlp.head.weight.T + mlp.head.bias
    torch.testing.assert_close(mlp(x), expected)
    assert L[2].in_features == 4 + 2


def test_out_activation_is_applied_to_the_head():
    torch.manual_seed(1)
    plain = MLP(2, 3, depth=2, width=16, out_activation="none")
    squashed = MLP(2, 3, depth=2, width=16, out_activation="sigmoid")
    squashed.load_state_dict(plain.state_dict())
    x = torch.randn(50, 2) * 10
    torch.testing.assert_close(squashed(x), torch.sigmoid(plain(x)))
    assert MLP(10, None, depth=2, width=8)(torch.randn(4, 10)).shape == (4, 8)

import math

import pytest
import torch

from nerfpipe.encoding import REFERENCE_BASE, PositionalEncoding, encoded_dim, positional_encoding
from nerfpipe.fields import NeRFField
from nerfpipe.mlp import MLP, count_parameters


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
    field = NeRFField(depth=1, width=8, xyz_freqs=3, dir_freqs=1)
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


def test_mlp_parameter_count_and_skip():
    mlp = MLP(10, 3, depth=3, width=8, skips=(2,))
    # layer0 10*8+8, layer1 8*8+8, layer2 (8+10)*8+8 (skip), head 8*3+3
    assert count_parameters(mlp) == (10 * 8 + 8) + (8 * 8 + 8) + (18 * 8 + 8) + (8 * 3 + 3)
    assert mlp(torch.randn(4, 10)).shape == (4, 3)
    assert MLP(10, None, depth=2, width=8)(torch.randn(4, 10)).shape == (4, 8)
    with pytest.raises(ValueError, match="skip indices"):
        MLP(10, 3, depth=3, width=8, skips=(3,))


def test_sigmoid_head_range():
    mlp = MLP(2, 3, depth=2, width=16, out_activation="sigmoid")
    y = mlp(torch.randn(100, 2) * 10).detach()
    assert float(y.min()) >= 0.0 and float(y.max()) <= 1.0

"""Benchmarks' own logic: bench.field_cost (forward matmul FLOPs per sample equal 2 x in x out summed over an MLP
field's linear layers, plane reads count 4 bilinear texels x channels per plane and scale) and bench.fast_samplers."""
import pytest
from torch import nn

from bench.field_cost import field_cost
from nerfpipe.nerf.fields import make_field


def test_mlp_field_flops_are_two_multiply_adds_per_weight():
    field = make_field("nerf5d", depth=3, width=16, skips=(), xyz_freqs=2, dir_freqs=1)
    linears = [m for m in field.modules() if isinstance(m, nn.Linear)]
    cost = field_cost(field, points=64)
    assert cost["matmul_flops_per_sample"] == pytest.approx(sum(2 * m.in_features * m.out_features for m in linears))
    assert cost["params"] == sum(p.numel() for p in field.parameters())
    assert cost["plane_reads_per_sample"] == 0


@pytest.mark.parametrize("kind, kw, reads", [
    ("planes", dict(resolutions=(4, 8), channels=3, depth=1, width=8), 3 * 4 * 3 * 2),
    ("kplanes", dict(resolutions=(4, 8, 16), time_resolution=5, channels=2, depth=1, width=8), 6 * 4 * 2 * 3),
])
def test_plane_reads_per_sample_by_hand(kind, kw, reads):
    assert field_cost(make_field(kind, **kw), points=32)["plane_reads_per_sample"] == reads


def test_fast_samplers_judges_the_report_claims_on_the_renamed_runs():
    """Every sampler and T- vs D-NeRF comparison of the report is asked of the planes members, none of the old."""
    from bench.fast_samplers import RENAME, renamed
    from nerfpipe.evaluation.claims import CLAIMS
    checks = [renamed(c) for claim in CLAIMS.values() for c in claim.checks if c.group in ("pretrain", "finetune")]
    names = {n for c in checks for n in c.runs}
    assert {"kplanes", "planes_deform", "planes_deform-mse", "planes_deform-uniform", "kplanes-delta",
            "kplanes-uniform"} <= names
    assert not any(n.partition("-")[0] in RENAME for n in names)


def test_a_copy_for_a_params_question_has_the_edit_and_no_results(tmp_path):
    import yaml

    from bench.in_copy import prepare
    work = prepare(str(tmp_path), "t", lambda p: p["capacity"].update(steps=7))
    assert yaml.safe_load((work / "params.yaml").read_text())["capacity"]["steps"] == 7
    assert (work / "dvc.yaml").is_file() and not (work / "dvc.lock").exists() and not (work / "metrics").exists()

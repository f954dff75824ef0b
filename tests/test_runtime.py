"""`precision: auto` picks bf16 only where bf16 matmuls run natively; runs record what it resolved to."""
import pytest
import torch

from nerfpipe.runtime import autocast, cpu_flags, resolve_precision

CPU = torch.device("cpu")


def test_cpu_flags_parse_x86_and_arm_cpuinfo(tmp_path):
    x86 = tmp_path / "x86"
    x86.write_text("processor\t: 0\nflags\t\t: fpu sse avx512f amx_bf16 amx_tile\n\nprocessor\t: 1\n")
    arm = tmp_path / "arm"
    arm.write_text("processor\t: 0\nFeatures\t: fp asimd bf16\n")
    assert {"avx512f", "amx_bf16"} <= cpu_flags(x86)
    assert "asimd" in cpu_flags(arm)
    assert cpu_flags(tmp_path / "missing") == set()


@pytest.mark.parametrize("flags, expected", [({"avx512f", "amx_bf16", "amx_tile"}, "bf16"),
                                              ({"avx512f", "avx512_bf16"}, "bf16"),
                                              ({"avx512f", "avx2"}, "fp32"), (set(), "fp32")])
def test_auto_takes_bf16_only_with_native_bf16_matmuls(flags, expected):
    assert resolve_precision("auto", CPU, flags) == expected


def test_explicit_precision_is_kept_and_an_unknown_one_is_refused():
    assert resolve_precision("fp32", CPU, {"amx_bf16"}) == "fp32"
    assert resolve_precision("bf16", CPU, set()) == "bf16"
    with pytest.raises(ValueError, match="'auto', 'fp32' or 'bf16', got 'fp16'"):
        resolve_precision("fp16", CPU)


def test_autocast_follows_the_resolved_precision():
    a = torch.randn(8, 8)
    with autocast(CPU, "bf16"):
        assert (a @ a).dtype == torch.bfloat16
    with autocast(CPU, "fp32"):
        assert (a @ a).dtype == torch.float32
    with autocast(CPU, "auto"):
        assert (a @ a).dtype == (torch.bfloat16 if resolve_precision("auto", CPU) == "bf16" else torch.float32)

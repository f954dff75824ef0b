"""`precision: auto` picks bf16 only where bf16 matmuls run natively; runs record what it resolved to; importing
nerfpipe pins MKL to its reproducible code path."""
import os
import subprocess
import sys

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


@pytest.mark.parametrize("preset, expected", [(None, "AVX2,STRICT"), ("AUTO", "AUTO")])
def test_importing_nerfpipe_pins_mkl_to_one_code_path_unless_the_user_chose_one(preset, expected):
    # A subprocess: MKL reads MKL_CBWR once, so this must hold in a process where nothing else set it.
    env = {k: v for k, v in os.environ.items() if k != "MKL_CBWR"}
    if preset is not None:
        env["MKL_CBWR"] = preset
    probe = "import nerfpipe, os, torch; print(os.environ['MKL_CBWR'])"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == expected

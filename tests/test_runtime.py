"""`precision: auto` picks bf16 only where bf16 matmuls run natively; runs record what it resolved to; importing
nerfpipe pins MKL to its reproducible code path; the trainers' Adam is torch's fused one where the device has it;
an evaluation measures its own peak memory."""
import os
import subprocess
import sys

import pytest
import torch

from nerfpipe.core.runtime import autocast, configure_runtime, cpu_flags, make_adam, resolve_precision, usable_cores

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


def test_make_adam_is_fused_on_the_cpu_and_takes_adams_first_step():
    # Adam's first step from zero moments: m_hat = g, v_hat = g^2, so p <- p - lr * g / (|g| + eps)
    p = torch.nn.Parameter(torch.tensor([1.0, -2.0, 0.5]))
    g = torch.tensor([0.3, -4.0, 1e-3])
    optimizer = make_adam([p], lr=0.1)
    assert optimizer.defaults["fused"] is True
    p.grad = g.clone()
    optimizer.step()
    expected = torch.tensor([1.0, -2.0, 0.5]) - 0.1 * g / (g.abs() + 1e-8)
    assert torch.allclose(p.detach(), expected, rtol=0, atol=1e-6)


def test_make_adam_falls_back_to_plain_adam_without_a_fused_kernel(monkeypatch):
    real_adam = torch.optim.Adam

    def adam_without_fused(params, lr, fused=None):
        if fused:
            raise RuntimeError("`fused=True` requires all the params to be floating point Tensors of supported devices")
        return real_adam(params, lr=lr)

    monkeypatch.setattr(torch.optim, "Adam", adam_without_fused)
    p = torch.nn.Parameter(torch.zeros(2))
    optimizer = make_adam(iter([p]), lr=0.01)     # a generator: the fallback must still see the parameters
    assert not optimizer.defaults.get("fused") and optimizer.param_groups[0]["params"] == [p]


def test_without_cpu_affinity_the_thread_count_falls_back_to_every_core(monkeypatch):
    """macOS and Windows have no os.sched_getaffinity: the stages still start, on os.cpu_count() threads."""
    threads = torch.get_num_threads()
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    monkeypatch.delenv("NERFPIPE_THREADS", raising=False)
    try:
        assert usable_cores() == 3
        assert configure_runtime()["threads"] == 3 == torch.get_num_threads()
    finally:
        torch.set_num_threads(threads)


def test_an_evaluation_reports_its_own_peak_memory_not_the_largest_of_the_process():
    from nerfpipe.core.measure import peak_rss_mb
    from nerfpipe.evaluation.scoring import reset_peak_rss
    block = torch.ones(400 * 2 ** 20 // 4)            # 400 MiB touched, then freed
    high = peak_rss_mb()
    del block
    if not reset_peak_rss():
        pytest.skip("this system has no peak-memory reset (/proc/self/clear_refs)")
    assert peak_rss_mb() < high - 300

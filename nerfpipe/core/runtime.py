"""How a run uses the machine: device choice, seeding, thread settings for reproducible results, autocast."""
from __future__ import annotations

import contextlib
import os
import random
from pathlib import Path

import numpy as np
import torch

THREADS_ENV = "NERFPIPE_THREADS"


def usable_cores() -> int:
    """The cores this process may run on: its CPU affinity where the OS has one (Linux), else every core."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def pick_device(prefer: str = "auto") -> torch.device:
    """``auto`` takes CUDA when available and the CPU otherwise."""
    if prefer == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(prefer)


def configure_runtime(threads: int | None = None) -> dict:
    """Fix the thread count (``NERFPIPE_THREADS``, else every core) and turn on deterministic algorithms.

    Returns what was set, for the run's summary. Call once at the start of a stage. (MKL's and OpenMP's settings
    are made on importing nerfpipe, before torch: :mod:`nerfpipe.runtime_env`.)"""
    if threads is None:
        threads = int(os.environ.get(THREADS_ENV, 0)) or usable_cores()
    if torch.get_num_threads() != threads:
        torch.set_num_threads(threads)
    if torch.cuda.is_available():
        # cuBLAS needs a fixed workspace for deterministic matmuls. Not on the CPU: there the setting changes none
        # of our kernels but fills every fresh allocation with NaN (a pure cost).
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
        torch.use_deterministic_algorithms(True, warn_only=True)
        torch.utils.deterministic.fill_uninitialized_memory = False
        torch.backends.cudnn.benchmark = False
    return {"threads": threads, "torch": torch.__version__, "mkl_cbwr": os.environ.get("MKL_CBWR", ""),
            "device": "cuda" if torch.cuda.is_available() else "cpu"}


def make_adam(parameters, lr: float, fused: bool = True) -> torch.optim.Adam:
    """Adam with torch's fused kernel (one pass per tensor instead of a dozen element-wise ops) where the device has
    it (CPU and CUDA), plain Adam elsewhere or with ``fused=False``. Same update rule; on the 4.1M parameters of a
    lego-sized ``planes`` field a step costs 4.6 ms against 24.6 (docs/PERFORMANCE.md)."""
    parameters = list(parameters)
    if not fused:
        return torch.optim.Adam(parameters, lr=lr)
    try:
        return torch.optim.Adam(parameters, lr=lr, fused=True)
    except RuntimeError:                     # no fused kernel for this device or dtype
        return torch.optim.Adam(parameters, lr=lr)


def seed_everything(seed: int) -> torch.Generator:
    random.seed(seed)
    np.random.seed(seed % (2 ** 32))
    torch.manual_seed(seed)
    return torch.Generator().manual_seed(seed)


# CPU flags of native bf16 matmuls (oneDNN uses them). Without them bf16 is emulated: measured on an AVX-512-only
# Xeon, a 2048^2 matmul ran at 19 GFLOP/s in bf16 against 109 in fp32 (README, "Known limitations").
FAST_BF16_CPU_FLAGS = ("amx_bf16", "avx512_bf16")


def cpu_flags(cpuinfo: str | Path = "/proc/cpuinfo") -> set[str]:
    """The CPU feature flags the kernel reports (empty where /proc/cpuinfo does not exist or has none)."""
    try:
        text = Path(cpuinfo).read_text()
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith(("flags", "Features")):
            return set(line.split(":", 1)[1].split())
    return set()


def fast_bf16(device: torch.device, flags: set[str] | None = None) -> bool:
    """Whether bf16 matmuls run natively (faster than fp32) on ``device``."""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    return bool((cpu_flags() if flags is None else flags) & set(FAST_BF16_CPU_FLAGS))


def resolve_precision(precision: str, device: torch.device, flags: set[str] | None = None) -> str:
    """``auto``: bf16 where the device has native bf16 matmuls, else fp32. Runs record what this resolved to."""
    if precision == "auto":
        return "bf16" if fast_bf16(device, flags) else "fp32"
    if precision in ("fp32", "bf16"):
        return precision
    raise ValueError(f"precision must be 'auto', 'fp32' or 'bf16', got {precision!r}")


def autocast(device: torch.device, precision: str):
    """bf16 autocast for matmuls (about 5x faster on AMX CPUs); encodings and compositing stay fp32."""
    if resolve_precision(precision, device) == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=torch.bfloat16)

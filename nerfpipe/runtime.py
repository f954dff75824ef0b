"""How a run uses the machine: device choice, seeding, thread settings for reproducible results, autocast."""
from __future__ import annotations

import contextlib
import os
import random

import numpy as np
import torch

# A fixed thread team: MKL's dynamic threading (on by default) may run a matmul with fewer threads when the machine
# is busy, which changes its reduction order; with it off, the same params and seed give the same numbers.
DETERMINISTIC_ENV = {"MKL_DYNAMIC": "FALSE", "OMP_DYNAMIC": "FALSE"}
THREADS_ENV = "NERFPIPE_THREADS"


def pick_device(prefer: str = "auto") -> torch.device:
    """``auto`` takes CUDA when available and the CPU otherwise."""
    if prefer == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(prefer)


def configure_runtime(threads: int | None = None) -> dict:
    """Fix the thread count (``NERFPIPE_THREADS``, else every core) and turn on deterministic algorithms.

    Returns what was set, for the run's summary. Call once at the start of a stage."""
    for key, value in DETERMINISTIC_ENV.items():
        os.environ.setdefault(key, value)
    if threads is None:
        threads = int(os.environ.get(THREADS_ENV, 0)) or len(os.sched_getaffinity(0))
    if torch.get_num_threads() != threads:
        torch.set_num_threads(threads)
    if torch.cuda.is_available():
        # cuBLAS needs a fixed workspace for deterministic matmuls. Not on the CPU: there the setting changes none
        # of our kernels but fills every fresh allocation with NaN (a pure cost).
        os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")
        torch.use_deterministic_algorithms(True, warn_only=True)
        torch.utils.deterministic.fill_uninitialized_memory = False
        torch.backends.cudnn.benchmark = False
    return {"threads": threads, "torch": torch.__version__,
            "device": "cuda" if torch.cuda.is_available() else "cpu"}


def seed_everything(seed: int) -> torch.Generator:
    random.seed(seed)
    np.random.seed(seed % (2 ** 32))
    torch.manual_seed(seed)
    return torch.Generator().manual_seed(seed)


def autocast(device: torch.device, precision: str):
    """bf16 autocast for matmuls (about 5x faster on AMX CPUs); encodings and compositing stay fp32."""
    if precision == "fp32":
        return contextlib.nullcontext()
    if precision == "bf16":
        return torch.autocast(device_type=device.type, dtype=torch.bfloat16)
    raise ValueError(f"precision must be 'fp32' or 'bf16', got {precision!r}")

"""One Adam step on the default field's parameters (4x128, PE 10/4): the default per-tensor loop, `foreach` and
`fused` (one kernel per tensor), in ms on this machine. Asserts nothing.

    python -m bench.adam_step [--steps 500]
"""
from __future__ import annotations

import argparse
import time

import torch

from nerfpipe.fields.nerf import NeRFField
from nerfpipe.mlp import count_parameters
from nerfpipe.runtime import configure_runtime

VARIANTS = {"loop (default)": {}, "foreach": {"foreach": True}, "fused": {"fused": True}}


def default_field() -> NeRFField:
    return NeRFField(depth=4, width=128, skips=(), xyz_freqs=10, dir_freqs=4)


def time_step(options: dict, steps: int) -> float:
    field = default_field()
    optimizer = torch.optim.Adam(field.parameters(), lr=1e-3, **options)
    for p in field.parameters():
        p.grad = torch.randn_like(p)
    for _ in range(50):                       # warm-up: state allocation, first-call dispatch
        optimizer.step()
    start = time.perf_counter()
    for _ in range(steps):
        optimizer.step()
    return (time.perf_counter() - start) / steps * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    args = ap.parse_args()
    configure_runtime()
    n = count_parameters(default_field())
    print(f"Adam step on {n} parameters ({torch.get_num_threads()} threads)")
    for name, options in VARIANTS.items():
        print(f"{name:<15} {time_step(options, args.steps):.3f} ms")


if __name__ == "__main__":
    main()

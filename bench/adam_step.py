"""One Adam step on the default field's parameters (4x128, PE 10/4) and on a lego-sized ``planes`` field (64/128/256
texels, 16 channels): the per-tensor loop (torch's default), `foreach` and `fused` (one kernel per tensor, what
nerfpipe.core.runtime.make_adam picks), in ms on this machine. Asserts nothing.

    python -m bench.adam_step [--steps 500]
"""
from __future__ import annotations

import argparse
import time

import torch

from nerfpipe.core.runtime import configure_runtime
from nerfpipe.nerf.fields.nerf import NeRFField
from nerfpipe.nerf.fields.planes import TriPlaneField
from nerfpipe.nerf.mlp import count_parameters

VARIANTS = {"loop (default)": {}, "foreach": {"foreach": True}, "fused": {"fused": True}}


FIELDS = {"nerf5d 4x128": lambda: NeRFField(depth=4, width=128, skips=(), xyz_freqs=10, dir_freqs=4),
          "planes 64/128/256": lambda: TriPlaneField(resolutions=(64, 128, 256), channels=16)}


def time_step(make_field, options: dict, steps: int) -> float:
    field = make_field()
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
    for field_name, make_field in FIELDS.items():
        print(f"Adam step on {field_name}: {count_parameters(make_field())} parameters "
              f"({torch.get_num_threads()} threads)")
        for name, options in VARIANTS.items():
            print(f"  {name:<15} {time_step(make_field, options, args.steps):.3f} ms")


if __name__ == "__main__":
    main()

"""Time one training step (forward, backward, Adam) of the widest 2D-ablation config; print ms/step and GFLOP/s.

Usage: python -m bench.bench_fit2d [--layers 5 --width 1024 --freqs 10 --batch 4096 --precision bf16]
"""
from __future__ import annotations

import argparse
import time

import torch

from nerfpipe.config.fit2d import Fit2DModelConfig
from nerfpipe.core.runtime import autocast, pick_device
from nerfpipe.fit2d.fit import ImageField


def linear_macs(model: torch.nn.Module) -> int:
    return sum(m.in_features * m.out_features for m in model.modules() if isinstance(m, torch.nn.Linear))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--layers", type=int, default=5)
    ap.add_argument("--width", type=int, default=1024)
    ap.add_argument("--freqs", type=int, default=10)
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--precision", choices=["fp32", "bf16", "both"], default="both")
    ap.add_argument("--steps", type=int, default=20)
    args = ap.parse_args()
    device = pick_device()
    torch.manual_seed(0)
    model = ImageField(Fit2DModelConfig(layers=args.layers, width=args.width, freqs=args.freqs, pe=True)).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    xy = torch.rand(args.batch, 2, device=device) * 2 - 1
    target = torch.rand(args.batch, 3, device=device)
    flops_per_step = 6 * linear_macs(model) * args.batch  # forward 2*MACs, backward about twice that
    precisions = ["fp32", "bf16"] if args.precision == "both" else [args.precision]
    print(f"device={device} threads={torch.get_num_threads()} layers={args.layers} width={args.width} "
          f"freqs={args.freqs} batch={args.batch} GFLOP/step={flops_per_step / 1e9:.2f}")
    for precision in precisions:
        def step():
            with autocast(device, precision):
                pred = model(xy)
            loss = torch.mean((pred.float() - target) ** 2)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        for _ in range(3):
            step()
        if device.type == "cuda":
            torch.cuda.synchronize()
        t0 = time.perf_counter()
        for _ in range(args.steps):
            step()
        if device.type == "cuda":
            torch.cuda.synchronize()
        sec = (time.perf_counter() - t0) / args.steps
        print(f"{precision}: {sec * 1e3:8.1f} ms/step  {flops_per_step / sec / 1e9:8.1f} GFLOP/s")


if __name__ == "__main__":
    main()

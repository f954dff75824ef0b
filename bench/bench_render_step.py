"""Time one NeRF training step (coarse + fine forward, backward, Adam) for nerf5d, fp32 vs bf16 autocast.

Prints ms/step; asserts nothing. Sizes: ``cpu`` is the calibrated CPU setup (4x128 trunk, 1024 rays, 64 stratified
samples, no fine pass, see ../shared/notes/cpu-calibration.md), ``cpu_hier`` adds a 64-sample fine pass, ``report`` is
the paper's 8x256, 1024 rays, 64 + 128 samples with separate coarse and fine networks. ``occupancy`` is params.yaml's
CPU default: 96 samples over the ray's chord through the scene box [-1.5, 1.5]^3, of which only those in occupied
cells (here a ball of radius 0.7, about 5 % of a 64^3 grid, like a trained lego grid) reach the network; the
printed samples are the mean evaluated per ray. The grid update (every 16 steps in training) is timed separately.

    .venv/bin/python bench/bench_render_step.py [--sizes cpu report] [--steps 3] [--device auto]
"""
from __future__ import annotations

import argparse
import time

import torch

from nerfpipe.core.runtime import autocast, pick_device
from nerfpipe.nerf.fields import make_field
from nerfpipe.nerf.render import OccupancyGrid, grid_density_fn, render_rays

SIZES = {  # name: (depth, width, rays, n_coarse, n_fine, separate fine network)
    "occupancy": (4, 128, 1024, 96, 0, False),  # params.yaml's CPU default: occupancy-grid sampling
    "cpu": (4, 128, 1024, 64, 0, False),
    "hier": (4, 128, 1024, 32, 32, False),      # the hierarchical variant: fine pass through the coarse network
    "cpu_hier": (4, 128, 1024, 64, 64, True),
    "report": (8, 256, 1024, 64, 128, True),
}


def ball_grid(device: torch.device) -> OccupancyGrid:
    grid = OccupancyGrid(bound=1.5, resolution=64).to(device)
    grid.occupied.copy_(grid.cell_centres().norm(dim=-1) < 0.7)
    return grid


def bench(size: str, precision: str, steps: int, device: torch.device) -> tuple[float, float]:
    """(ms per training step, mean network queries per ray)."""
    depth, width, n_rays, n_coarse, n_fine, separate_fine = SIZES[size]
    grid = ball_grid(device) if size == "occupancy" else None
    queries = []
    torch.manual_seed(0)
    coarse = make_field("nerf5d", depth=depth, width=width).to(device)
    fine = make_field("nerf5d", depth=depth, width=width).to(device) if separate_fine else None
    params = list(coarse.parameters()) + (list(fine.parameters()) if fine is not None else [])
    opt = torch.optim.Adam(params, lr=5e-4)
    g = torch.Generator(device=device).manual_seed(0)
    # Blender-like rays: origins on a sphere of radius 4, looking at the origin, near 2 / far 6.
    rays_o = torch.nn.functional.normalize(torch.randn(n_rays, 3, device=device, generator=g), dim=-1) * 4.0
    rays_d = -rays_o / 4.0 + 0.1 * torch.randn(n_rays, 3, device=device, generator=g)
    target = torch.rand(n_rays, 3, device=device, generator=g)

    def step() -> None:
        out = render_rays(rays_o, rays_d, near=2.0, far=6.0, coarse=coarse, fine=fine, n_coarse=n_coarse,
                          n_fine=n_fine, perturb=True, white_background=True, precision=precision, generator=g,
                          grid=grid)
        queries.append(float(out["coarse"]["samples_per_ray"].float().mean()) if grid is not None else
                       n_coarse + (n_coarse + n_fine if n_fine else 0))
        loss = ((out["coarse"]["rgb"] - target) ** 2).mean()
        if out["fine"] is not None:
            loss = loss + ((out["fine"]["rgb"] - target) ** 2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    def sync() -> None:
        if device.type == "cuda":
            torch.cuda.synchronize()

    step()                                  # warm-up (allocator, autocast caches, oneDNN kernels)
    sync()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    sync()
    return (time.perf_counter() - start) / steps * 1e3, sum(queries) / len(queries)


def bench_grid_update(precision: str, device: torch.device) -> float:
    """ms for one full update of a 64^3 grid from the 4x128 field (262,144 density queries)."""
    field = make_field("nerf5d", depth=4, width=128).to(device)
    grid = OccupancyGrid(bound=1.5, resolution=64).to(device)
    fn = grid_density_fn(field, uses_time=False)
    with autocast(device, precision):
        grid.update(fn)
        start = time.perf_counter()
        grid.update(fn)
    if device.type == "cuda":
        torch.cuda.synchronize()
    return (time.perf_counter() - start) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    ap.add_argument("--precisions", nargs="+", default=["fp32", "bf16"], choices=["fp32", "bf16"])
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--device", default="auto")
    args = ap.parse_args()
    device = pick_device(args.device)
    print(f"device={device} torch={torch.__version__} threads={torch.get_num_threads()} steps={args.steps}")
    print(f"{'size':<9} {'net':<6} {'rays':>5} {'samples':>8} {'queries/ray':>11} {'precision':<9} {'ms/step':>9}")
    for size in args.sizes:
        depth, width, n_rays, n_coarse, n_fine, _ = SIZES[size]
        for precision in args.precisions:
            ms, queries = bench(size, precision, args.steps, device)
            print(f"{size:<9} {depth}x{width:<4} {n_rays:>5} {f'{n_coarse}+{n_fine}':>8} {queries:>11.1f} "
                  f"{precision:<9} {ms:>9.1f}", flush=True)
    if "occupancy" in args.sizes:
        for precision in args.precisions:
            print(f"grid update 64^3, {precision}: {bench_grid_update(precision, device):.0f} ms "
                  f"(every 16 steps in training)", flush=True)


if __name__ == "__main__":
    main()

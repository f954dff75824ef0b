"""What one sample costs each field: parameters, matmul FLOPs of a forward pass per sample (torch's FlopCounterMode:
mm / addmm / bmm; a training step costs about 3x that, forward + backward), and plane values read per sample
(bilinear: 4 texels x channels per plane and scale; grid_sample is not a matmul, so FlopCounterMode does not see it).

Members: every member of the default params (train_static.variants, pretrain.models), or that with ``--set`` edits
that add or change members as in bench.time_to_psnr (e.g. the 400 px planes). Asserts nothing.

    python -m bench.field_cost [--set 'pretrain.models.kplanes={field: kplanes, ...}' ...] [--out F.json]
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

from bench.time_to_psnr import apply_overrides
from nerfpipe.config.nerf import TRAINING_GROUPS, is_auto, member_run
from nerfpipe.core.params import load_params
from nerfpipe.nerf.fields import TriPlaneField, field_from_config
from nerfpipe.nerf.fields.spacetime import SpaceTimePlanes

REPO = Path(__file__).resolve().parents[1]
POINTS = 4096


def plane_reads(field: torch.nn.Module) -> int:
    """Plane values a field reads per sample: 4 bilinear texels x channels, per plane and scale."""
    reads = 0
    for module in field.modules():
        if isinstance(module, SpaceTimePlanes):
            reads += 6 * 4 * module.channels * len(module.resolutions)
        elif isinstance(module, TriPlaneField):
            reads += 3 * 4 * module.channels * len(module.resolutions)
    return reads


def field_cost(field: torch.nn.Module, points: int = POINTS) -> dict:
    """Parameters, forward matmul FLOPs per sample and plane reads per sample of one field (fp32, eval mode)."""
    field.eval()
    g = torch.Generator().manual_seed(0)
    x = torch.rand(points, 3, generator=g) * 2.0 - 1.0
    d = torch.nn.functional.normalize(torch.randn(points, 3, generator=g), dim=-1)
    t = torch.rand(points, 1, generator=g)
    counter = FlopCounterMode(display=False)
    with torch.no_grad(), counter:
        field(x, d if getattr(field, "uses_directions", False) else None,
              t if getattr(field, "uses_time", False) else None)
    return {"params": sum(p.numel() for p in field.parameters()),
            "matmul_flops_per_sample": counter.get_total_flops() / points,
            "plane_reads_per_sample": plane_reads(field)}


def members(params: dict) -> list[tuple[str, str, object]]:
    """(group, name, FieldConfig) of every member that names its field (not ``{model: auto}``)."""
    out = []
    for group, g in TRAINING_GROUPS.items():
        for name, node in params[g.stage][g.members].items():
            if not is_auto(node):
                out.append((group, name, member_run(params, group, name).field))
    return out


def markdown(rows: list[dict]) -> str:
    lines = ["| group | member | parameters | matmul MFLOP / sample (forward) | plane values read / sample |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['group']} | {r['member']} | {r['params']:,} | {r['matmul_flops_per_sample'] / 1e6:.3f} | "
                     f"{r['plane_reads_per_sample'] or '-'} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    params = load_params(REPO / "params.yaml")
    edits = apply_overrides(params, args.set)
    torch.manual_seed(0)
    rows = [{"group": group, "member": name, **field_cost(field_from_config(cfg))}
            for group, name, cfg in members(params)]
    print(markdown(rows))
    if args.out:
        Path(args.out).write_text(json.dumps({"overrides": edits, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()

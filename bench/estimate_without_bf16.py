"""What a timed run (``bench.pipeline_time``, measured in bf16) would take on 2 cores without native bf16, stage
group by stage group, from ratios measured between the two kinds of host. An estimate, not a measurement: run
``bench.pipeline_time`` on such a host to measure it.

    python -m bench.estimate_without_bf16 bench/results/pipeline_time_lego_zen5_bf16_p1000.json [--out FILE]

Prints one line per group and the total in minutes; ``--out`` also writes them as JSON. Asserts nothing.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

# How much longer each kind of work took on 2 AVX2-only AMD EPYC cores (fp32) than on 2 Zen 5 cores in bf16:
# a lego training step (nerf5d, bench/results/time_to_psnr_avx2.json against the Zen 5 runs), a 400 px render
# (time_to_psnr_avx2.json's render_seconds_per_view against render_speed_zen5_bf16.json), and the pipeline's
# checks and report (no matmuls: pipeline_time_avx2_fp32.json against pipeline_time_zen5_bf16.json).
RATIOS = {"training": 2.2, "evaluations and maps": 2.8, "the rest": 1.9}
GROUPS = {
    "training": ("ablate2d", "capacity_static", "capacity_dynamic", "train_static", "pretrain", "finetune_uniform",
                 "finetune_mse", "finetune_delta", "stability_static", "stability_dynamic"),
    "evaluations and maps": ("eval_static", "eval_pretrain", "eval_finetune", "weightmap_mse", "weightmap_delta"),
}


def group_of(family: str) -> str:
    return next((group for group, families in GROUPS.items() if family in families), "the rest")


def estimate(run: dict) -> dict:
    """Minutes per group as measured and as estimated, and the totals."""
    measured = dict.fromkeys(RATIOS, 0.0)
    for family, record in run["families"].items():
        measured[group_of(family)] += record["seconds"] / 60
    estimated = {group: minutes * RATIOS[group] for group, minutes in measured.items()}
    return {"source_cpu": run.get("cpu_model"), "source_precision": run.get("precision", run.get("precision_auto")),
            "ratios": RATIOS, "measured_minutes": measured, "estimated_minutes": estimated,
            "measured_total_minutes": sum(measured.values()), "estimated_total_minutes": sum(estimated.values())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="a bench.pipeline_time JSON record")
    ap.add_argument("--out", help="also write the estimate here (JSON)")
    args = ap.parse_args()
    result = {"run": args.run, **estimate(json.loads(Path(args.run).read_text()))}
    for group, minutes in result["measured_minutes"].items():
        print(f"{group:22s} {minutes:6.1f} min measured x {RATIOS[group]:.1f} = "
              f"{result['estimated_minutes'][group]:6.1f} min")
    print(f"{'all':22s} {result['measured_total_minutes']:6.1f} min measured -> "
          f"{result['estimated_total_minutes']:6.1f} min estimated without native bf16")
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()

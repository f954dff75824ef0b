"""Two runs of the same pipeline, claim by claim: the verdict and paired difference of each claim in two reports'
claims tables (e.g. the committed bf16 run and a copy run with every ``precision: fp32`` on AVX2 kernels), and
whether the verdicts agree.

    python -m bench.compare_verdicts reports/report.md /tmp/copy/reports/report.md [--labels bf16 fp32]

Prints a markdown table and the count of agreeing claims. Asserts nothing.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from nerfpipe.pipeline.readme import claims_block, claims_rows

DIFFERENCE = "ours: paired difference [95 % CI]"


def compare(a: str, b: str, source_a: str = "a", source_b: str = "b") -> list[tuple[tuple[str, str], dict, dict]]:
    """(claim, row in a, row in b) for every claim of ``a``; a claim missing from ``b`` gets an empty row."""
    rows_a = claims_rows(claims_block(a, source_a), source_a)
    rows_b = claims_rows(claims_block(b, source_b), source_b)
    return [(key, row, rows_b.get(key, {})) for key, row in rows_a.items()]


def table(pairs: list[tuple[tuple[str, str], dict, dict]], labels: tuple[str, str]) -> str:
    lines = [f"| seed | claim | {labels[0]} | {labels[1]} | agree |", "|---|---|---|---|---|"]
    for (section, claim), a, b in pairs:
        agree = "yes" if a.get("verdict") == b.get("verdict") else "**no**"
        lines.append(f"| {section} | {claim} | {a.get('verdict', '-')}: {a.get(DIFFERENCE, '')} | "
                     f"{b.get('verdict', 'missing')}: {b.get(DIFFERENCE, '')} | {agree} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report_a")
    ap.add_argument("report_b")
    ap.add_argument("--labels", nargs=2, default=("a", "b"))
    args = ap.parse_args()
    pairs = compare(Path(args.report_a).read_text(), Path(args.report_b).read_text(), args.report_a, args.report_b)
    print(table(pairs, tuple(args.labels)))
    agree = sum(a.get("verdict") == b.get("verdict") for _, a, b in pairs)
    print(f"\n{agree} of {len(pairs)} verdicts agree")


if __name__ == "__main__":
    main()

"""The seed report's claims rendered: the quote, then one line per comparison with its verdict and the numbers
behind it (:mod:`nerfpipe.evaluation.claims` holds them as data); a comparison whose runs this run did not make says
"not run"."""
from __future__ import annotations

from typing import Callable

import pandas as pd

from nerfpipe.evaluation import verdicts
from nerfpipe.evaluation.claims import CLAIMS, NAME_COLUMN, Chain, Claim, Comparison, Judgement, Worst, judge

# The claims table sits between these in reports/report.md and in README.md (nerfpipe.pipeline.readme copies it).
TABLE_BEGIN, TABLE_END = "<!-- claims-table:begin -->", "<!-- claims-table:end -->"


def quote(claim: Claim) -> str:
    return f"> {claim.quote} ({claim.section})"


def not_run_reason(check: Comparison, runs: pd.DataFrame) -> str:
    """Why a comparison has no verdict: a run it names is absent, or its metric was not scored."""
    col = NAME_COLUMN[check.group]
    present = set(runs[col]) if not runs.empty and col in runs else set()
    missing = [r for r in check.runs if r not in present]
    if missing:
        return f"this run has no `{'`, `'.join(missing)}` in metrics/{check.group}"
    base = check.metric.rsplit("_", 1)[0]
    if check.metric.endswith(("_moving", "_static")) and base in runs:     # scored on whole frames, not on a part
        return (f"`{check.metric}` needs motion masks, which real frames lack (the fine-tuning evaluation's "
                "`region` stands in for them)")
    return f"`{check.metric}` is not scored in metrics/{check.group} (the evaluation's `perceptual` list)"


def check_line(check: Comparison, runs: pd.DataFrame, moving_floor_db: float | None = None) -> str:
    """``- <label>: **<verdict>** (<the differences>).``"""
    j = judge(check, runs, moving_floor_db)
    if j.verdict == "not run":
        return f"- {check.label}: not run ({not_run_reason(check, runs)})."
    if j.verdict == "not testable here":
        return (f"- {check.label}: **not testable here** ({j.note}; the difference would be "
                f"{verdicts.fmt(j.differences[0][1], check.metric)}).")
    return f"- {check.label}: **{j.verdict}** ({differences_text(check, j, verdicts.fmt)})."


def differences_text(check: Comparison, j: Judgement, fmt: Callable[[verdicts.Difference, str], str]) -> str:
    """The differences behind a verdict, each written by ``fmt`` (:func:`verdicts.fmt` or ``fmt_short``)."""
    if isinstance(check, Chain):
        return "; ".join(f"{what}: {fmt(d, check.metric)}" for what, d in j.differences)
    if isinstance(check, Worst):
        closest, d = j.differences[0]
        return f"`{closest}` - `{check.name}`, the closest row: {fmt(d, check.metric)}"
    return fmt(j.differences[0][1], check.metric)


def render_claim(claim: Claim, runs: pd.DataFrame, moving_floor_db: float | None = None) -> list[str]:
    """The quote and a verdict line per comparison (``moving_floor_db``: see
    :func:`nerfpipe.evaluation.claims.moving_part_testable`)."""
    return [quote(claim), "", *(check_line(c, runs, moving_floor_db) for c in claim.checks), ""]


def claims_table(runs_of: Callable[[str], pd.DataFrame], moving_floor_db: float | None = None) -> list[str]:
    """Every comparison of every seed claim in one markdown table: where the seed says it, the comparison, the
    verdict and the paired difference behind it (``runs_of(group)``: the per-run metrics of a group)."""
    lines = [TABLE_BEGIN, "", "| seed | comparison | the seed's figure | verdict | ours: paired difference [95 % CI] |",
             "|---|---|---|---|---|"]
    for claim in CLAIMS.values():
        for check in claim.checks:
            runs = runs_of(check.group)
            j = judge(check, runs, moving_floor_db)
            ours = (not_run_reason(check, runs) if j.verdict == "not run"
                    else differences_text(check, j, verdicts.fmt_short))
            lines.append(f"| {claim.section} | {check.label} | {check.seed_says or 'none (qualitative)'} | "
                         f"{j.verdict} | {ours} |")
    return [*lines, "", TABLE_END]

"""The seed report's claims rendered: the quote, then one line per comparison with its verdict and the numbers
behind it (:mod:`nerfpipe.evaluation.claims` holds them as data); a comparison whose runs this run did not make says
"not run"."""
from __future__ import annotations

import pandas as pd

from nerfpipe.evaluation import verdicts
from nerfpipe.evaluation.claims import Chain, Claim, Comparison, Worst, judge


def quote(claim: Claim) -> str:
    return f"> {claim.quote} ({claim.section})"


def check_line(check: Comparison, runs: pd.DataFrame, moving_floor_db: float | None = None) -> str:
    """``- <label>: **<verdict>** (<the differences>).``"""
    j = judge(check, runs, moving_floor_db)
    if j.verdict == "not run":
        return f"- {check.label}: not run (this run has no `{'`, `'.join(check.runs)}` in metrics/{check.group})."
    if j.verdict == "not testable here":
        return (f"- {check.label}: **not testable here** ({j.note}; the difference would be "
                f"{verdicts.fmt(j.differences[0][1], check.metric)}).")
    if isinstance(check, Chain):
        detail = "; ".join(f"{what}: {verdicts.fmt(d, check.metric)}" for what, d in j.differences)
    elif isinstance(check, Worst):
        closest, d = j.differences[0]
        detail = f"the closest row, `{closest}`, beats `{check.name}` by {verdicts.fmt(d, check.metric)}"
    else:
        detail = verdicts.fmt(j.differences[0][1], check.metric)
    return f"- {check.label}: **{j.verdict}** ({detail})."


def render_claim(claim: Claim, runs: pd.DataFrame, moving_floor_db: float | None = None) -> list[str]:
    """The quote and a verdict line per comparison (``moving_floor_db``: see
    :func:`nerfpipe.evaluation.claims.moving_part_testable`)."""
    return [quote(claim), "", *(check_line(c, runs, moving_floor_db) for c in claim.checks), ""]

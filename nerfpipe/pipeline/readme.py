"""README.md's results table is the report's claims table, copied, never typed: ``python -m
nerfpipe.pipeline.readme`` replaces README's block between the claims-table markers with reports/report.md's, and
tests/test_readme.py fails when the two differ (after a `dvc repro` that changed a verdict, run this)."""
from __future__ import annotations

import sys
from pathlib import Path

from nerfpipe.pipeline import paths
from nerfpipe.reporting.claims import TABLE_BEGIN, TABLE_END

README = Path("README.md")


def claims_block(text: str, source: str) -> str:
    """The text from the begin marker to the end marker (both included); ``source`` names the file in the error."""
    begin, end = text.find(TABLE_BEGIN), text.find(TABLE_END)
    if begin < 0 or end < begin:
        raise ValueError(f"{source}: no claims table between {TABLE_BEGIN!r} and {TABLE_END!r}")
    return text[begin:end + len(TABLE_END)]


def synced(readme: str, report: str) -> str:
    """``readme`` with its claims table replaced by ``report``'s."""
    old = claims_block(readme, str(README))
    return readme.replace(old, claims_block(report, str(paths.REPORT)))


if __name__ == "__main__":
    before = README.read_text()
    after = synced(before, paths.REPORT.read_text())
    README.write_text(after)
    print(f"{README}: claims table {'updated' if after != before else 'already current'}")
    sys.exit(0)

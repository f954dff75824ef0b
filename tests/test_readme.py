"""README.md's claims table is the committed report's, copied by nerfpipe.pipeline.readme: never typed, so it
cannot drift from the results."""
from pathlib import Path

import pytest

from nerfpipe.pipeline.readme import claims_block, synced
from nerfpipe.reporting.claims import TABLE_BEGIN, TABLE_END

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_shows_the_committed_reports_claims_table():
    readme, report = (ROOT / "README.md").read_text(), (ROOT / "reports" / "report.md").read_text()
    assert claims_block(readme, "README.md") == claims_block(report, "reports/report.md"), (
        "README.md's claims table differs from reports/report.md's: run `python -m nerfpipe.pipeline.readme`")


def test_a_changed_verdict_is_a_drift_that_the_copy_repairs():
    table = f"{TABLE_BEGIN}\n| Sec. 5 | the MSE sampler's PSNR is lower | holds | -0.09 dB |\n{TABLE_END}"
    readme = f"# nerfpipe\n\nintro\n\n{table}\n\nmore\n"
    report = "# report\n\n" + table.replace("| holds |", "| within noise |") + "\n"
    assert claims_block(readme, "README.md") != claims_block(report, "report.md")
    fixed = synced(readme, report)
    assert claims_block(fixed, "README.md") == claims_block(report, "report.md")
    assert fixed.startswith("# nerfpipe\n\nintro\n\n") and fixed.endswith("\n\nmore\n")


def test_a_file_without_the_markers_is_named():
    with pytest.raises(ValueError, match="README.md: no claims table"):
        claims_block("# nerfpipe\n", "README.md")

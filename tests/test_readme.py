"""README.md's claims table is the committed reports' claims tables joined by nerfpipe.pipeline.readme: never typed,
so it cannot drift from the results."""
from pathlib import Path

import pytest

from nerfpipe.pipeline.readme import claims_block, joined_table, read_reports, synced
from nerfpipe.reporting.claims import TABLE_BEGIN, TABLE_END

ROOT = Path(__file__).resolve().parents[1]
HEADER = ("| seed | comparison | the seed's figure | verdict | ours: paired difference [95 % CI] |\n"
          "|---|---|---|---|---|\n")


def report(verdict: str, difference: str = "-0.09 dB [-0.14, -0.04], 6 runs") -> str:
    return (f"# report\n\n{TABLE_BEGIN}\n\n{HEADER}| Sec. 5 | the MSE sampler's PSNR is lower | none (qualitative) | "
            f"{verdict} | {difference} |\n\n{TABLE_END}\n")


def test_the_readme_shows_the_committed_reports_claims_tables():
    readme = (ROOT / "README.md").read_text()
    assert claims_block(readme, "README.md") == joined_table(*read_reports(ROOT)), (
        "README.md's claims table differs from the reports' (reports/report.md, profiles/lego/reports/report.md): "
        "run `python -m nerfpipe.pipeline.readme`")


def test_each_profile_gets_its_own_column():
    table = joined_table(report("holds"), report("within noise", "+0.01 dB [-0.30, +0.32], 3 runs"))
    row = [ln for ln in table.splitlines() if ln.startswith("| Sec. 5")]
    assert row == ["| Sec. 5 | the MSE sampler's PSNR is lower | none (qualitative) | **holds**: -0.09 dB [-0.14, "
                   "-0.04], 6 runs | **within noise**: +0.01 dB [-0.30, +0.32], 3 runs |"]
    assert "not run (`make repro-lego`)" in joined_table(report("holds"), None)


def test_a_changed_verdict_is_a_drift_that_the_copy_repairs():
    readme = f"# nerfpipe\n\nintro\n\n{joined_table(report('holds'), None)}\n\nmore\n"
    changed = report("within noise")
    assert claims_block(readme, "README.md") != joined_table(changed, None)
    fixed = synced(readme, changed, None)
    assert claims_block(fixed, "README.md") == joined_table(changed, None)
    assert fixed.startswith("# nerfpipe\n\nintro\n\n") and fixed.endswith("\n\nmore\n")


def test_a_file_without_the_markers_is_named():
    with pytest.raises(ValueError, match="README.md: no claims table"):
        claims_block("# nerfpipe\n", "README.md")


def test_a_row_that_does_not_fit_the_header_is_named():
    bad = report("holds").replace(", 6 runs |", ", 6 runs | extra |")
    with pytest.raises(ValueError, match="has 6 cells, the header 5"):
        joined_table(bad, None)


def test_the_readme_shows_the_committed_timed_runs():
    from nerfpipe.pipeline.readme import SPEED_BEGIN, SPEED_END, block, read_speed_runs, speed_table
    readme = (ROOT / "README.md").read_text()
    assert block(readme, "README.md", SPEED_BEGIN, SPEED_END) == speed_table(read_speed_runs(ROOT)), (
        "README.md's speed table differs from bench/results: run `python -m nerfpipe.pipeline.readme`")


def test_the_speed_table_sums_stage_families_into_parts_and_minutes():
    from nerfpipe.pipeline.readme import speed_table
    rec = {"date": "2026-12-24", "cpu_model": "AMD EPYC", "precision_auto": "bf16", "total_seconds": 1200.0,
           "families": {"ablate2d": {"seconds": 60.0}, "table2d": {"seconds": 30.0},
                        "train_static": {"seconds": 300.0}, "eval_static": {"seconds": 60.0}}}
    row = [ln for ln in speed_table([("demo", rec)]).splitlines() if ln.startswith("| demo")]
    assert row == ["| demo | 2026-12-24 | AMD EPYC, bf16 | 1.5 | 0.0 | 6.0 | 0.0 | 0.0 | 0.0 | **20.0** |"]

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


def test_the_readmes_facts_are_the_committed_results():
    from nerfpipe.pipeline.readme import FACT, with_facts
    readme = (ROOT / "README.md").read_text()
    assert len(FACT.findall(readme)) >= 8
    assert with_facts(readme, ROOT) == readme, (
        "a fact in README.md differs from the committed results: run `python -m nerfpipe.pipeline.readme`")


def test_a_stale_fact_is_repaired_and_an_unknown_one_named(tmp_path):
    from nerfpipe.pipeline.readme import with_facts
    facts = {"lego_mask_percent": lambda root: "4.1"}
    text = "the mask covers <!-- fact:lego_mask_percent -->97.8<!-- /fact --> % of the pixels"
    assert with_facts(text, tmp_path, facts) == "the mask covers <!-- fact:lego_mask_percent -->4.1<!-- /fact --> % of the pixels"
    with pytest.raises(ValueError, match="unknown fact 'lego_iou'.*known: lego_mask_percent"):
        with_facts("<!-- fact:lego_iou -->0.5<!-- /fact -->", tmp_path, facts)


def test_the_mask_facts_read_each_seeds_metrics(tmp_path):
    import json

    from nerfpipe.pipeline.readme import FACTS
    folder = tmp_path / "metrics" / "weightmaps"
    folder.mkdir(parents=True)
    for seed, (iou, report_iou) in enumerate([(0.5, 0.125), (0.25, 0.0625)]):
        (folder / f"delta-{seed}.json").write_text(json.dumps(
            {"mask": "occupancy", "iou": iou, "mask_fraction": 0.1, "variants": {"report": {"iou": report_iou}}}))
    assert FACTS["default_mask_iou"](tmp_path) == "0.50 / 0.25"
    assert FACTS["default_report_mask_iou"](tmp_path) == "0.12 / 0.06"
    assert FACTS["default_mask"](tmp_path) == "`occupancy`"
    with pytest.raises(FileNotFoundError, match="profiles/lego/metrics/weightmaps: no delta"):
        FACTS["lego_mask_percent"](tmp_path)

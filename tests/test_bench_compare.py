"""bench.compare_verdicts pairs two reports' claims by (section, claim) and says where their verdicts differ."""
from bench.compare_verdicts import compare, table
from nerfpipe.reporting.claims import TABLE_BEGIN, TABLE_END

HEADER = ("| seed | comparison | the seed's figure | verdict | ours: paired difference [95 % CI] |\n"
          "|---|---|---|---|---|\n")


def report(*rows: tuple[str, str, str]) -> str:
    body = "".join(f"| {s} | {c} | none | {v} | +0.10 dB [-0.1, +0.3], 5 seeds |\n" for s, c, v in rows)
    return f"{TABLE_BEGIN}\n\n{HEADER}{body}\n{TABLE_END}\n"


def test_claims_pair_by_section_and_claim_and_disagreements_are_marked():
    a = report(("Sec. 3", "5D beats 3D", "holds"), ("Sec. 5", "MSE is lower", "within noise"))
    b = report(("Sec. 5", "MSE is lower", "within noise"), ("Sec. 3", "5D beats 3D", "within noise"))
    pairs = compare(a, b)
    assert [(key, x["verdict"], y["verdict"]) for key, x, y in pairs] == [
        (("Sec. 3", "5D beats 3D"), "holds", "within noise"), (("Sec. 5", "MSE is lower"), "within noise", "within noise")]
    lines = table(pairs, ("bf16", "fp32")).splitlines()
    assert lines[0] == "| seed | claim | bf16 | fp32 | agree |"
    assert lines[2].endswith("| **no** |") and lines[3].endswith("| yes |")


def test_a_claim_missing_from_the_second_report_says_so():
    pairs = compare(report(("Sec. 6", "delta helps", "holds")), report())
    assert "| missing:  | **no** |" in table(pairs, ("a", "b"))

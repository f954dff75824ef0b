"""README.md's numbers come from committed results, never typed: ``python -m nerfpipe.pipeline.readme`` joins
reports/report.md's claims table (the default profile) and profiles/lego/reports/report.md's (the report's own
data) claim by claim, builds the speed table from the committed ``bench.pipeline_time`` runs, each between its
markers in README.md, and fills each inline ``<!-- fact:NAME -->value<!-- /fact -->`` from :data:`FACTS`;
tests/test_readme.py fails when README differs from them (after a `dvc repro` that changed a result, or a new timed
run, run this)."""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Callable

import yaml

from nerfpipe.image.metrics import REPORT_PSNR_OFFSET_DB
from nerfpipe.pipeline import paths
from nerfpipe.reporting.claims import TABLE_BEGIN, TABLE_END

README = Path("README.md")
LEGO = Path("profiles/lego")
LEGO_REPORT = LEGO / paths.REPORT
COLUMNS = ("seed", "comparison", "the seed's figure", "default (procedural scenes)", "lego profile (400 px)")


SPEED_BEGIN, SPEED_END = "<!-- speed-table:begin -->", "<!-- speed-table:end -->"
# the timed runs the speed table shows: what ran, and its bench.pipeline_time record
DEFAULT_TIMED = "bench/results/pipeline_time_default_zen5_bf16.json"
DEFAULT_TIMED_FP32 = "bench/results/pipeline_time_default_zen5_fp32_avx2.json"
LEGO_TIMED = "bench/results/pipeline_time_lego_zen5_bf16_p1000.json"
# bench.estimate_without_bf16 of the bf16 runs above: their time on 2 cores without native bf16
DEFAULT_ESTIMATE = "bench/results/estimate_without_bf16_default.json"
LEGO_ESTIMATE = "bench/results/estimate_without_bf16_lego.json"
SPEED_RUNS = (
    ("default profile", DEFAULT_TIMED),
    ("default profile", DEFAULT_TIMED_FP32),
    ("lego profile", LEGO_TIMED),
)
# stage families by part of the pipeline (a family missing from a run counts 0 there)
SPEED_PARTS = (
    ("2D fit", ("prepare_image", "ablate2d", "table2d")),
    ("right-sizing", ("capacity_static", "capacity_dynamic", "capacity_choice")),
    ("static NeRF", ("train_static", "eval_static")),
    ("dynamic pretraining", ("pretrain", "eval_pretrain")),
    ("weight maps", ("weightmap_mse", "weightmap_delta")),
    ("fine-tuning", ("finetune_uniform", "finetune_mse", "finetune_delta", "eval_finetune")),
)


def block(text: str, source: str, begin_marker: str = TABLE_BEGIN, end_marker: str = TABLE_END) -> str:
    """The text from the begin marker to the end marker (both included); ``source`` names the file in the error."""
    begin, end = text.find(begin_marker), text.find(end_marker)
    if begin < 0 or end < begin:
        what = "claims table" if begin_marker == TABLE_BEGIN else "speed table"
        raise ValueError(f"{source}: no {what} between {begin_marker!r} and {end_marker!r}")
    return text[begin:end + len(end_marker)]


def claims_block(text: str, source: str) -> str:
    return block(text, source)


def speed_table(records: list[tuple[str, dict]]) -> str:
    """One row per timed run: its machine and precision, minutes per part of the pipeline and in all."""
    head = ["run", "date", "CPU (2 cores), precision", *(name for name, _ in SPEED_PARTS), "all"]
    lines = [SPEED_BEGIN, "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, rec in records:
        fam = rec["families"]
        parts = [sum(fam.get(f, {}).get("seconds", 0.0) for f in families) / 60 for _, families in SPEED_PARTS]
        kernels = rec.get("aten_cpu_capability")
        cpu = (f"{rec.get('cpu_model') or rec.get('machine')}, {rec.get('precision', rec.get('precision_auto', '?'))}"
               + (f" on {kernels.upper()} kernels" if kernels else ""))
        lines.append(f"| {label} | {rec['date']} | {cpu} | " + " | ".join(f"{m:.1f}" for m in parts)
                     + f" | **{rec['total_seconds'] / 60:.1f}** |")
    return "\n".join([*lines, "", "Minutes; `all` includes the checks, scenes, stability probes and the report.", "",
                      SPEED_END])


FACT = re.compile(r"<!-- fact:(\w+) -->(.*?)<!-- /fact -->", re.S)


def _param(root: Path, params: Path, key: str):
    value = yaml.safe_load((root / params).read_text())
    for part in key.split("."):
        value = value[part]
    return value


def _delta_masks(root: Path, profile: Path = Path(".")) -> list[dict]:
    files = sorted((root / profile / paths.METRICS / "weightmaps").glob("delta-*.json"))
    if not files:
        raise FileNotFoundError(f"{profile / paths.METRICS / 'weightmaps'}: no delta-*.json (run `dvc repro` there)")
    return [json.loads(f.read_text()) for f in files]


def _per_seed(values: list[float], fmt: str) -> str:
    return " / ".join(format(v, fmt) for v in values)


def _metric_seconds(root: Path, size: int, metric: str) -> str:
    rows = json.loads((root / "bench/results/metric_speed.json").read_text())
    return f"{next(r for r in rows if r['size'] == size)[metric]:.1f}"


def _minutes(root: Path, record: str) -> str:
    return f"{json.loads((root / record).read_text())['total_seconds'] / 60:.0f}"


def _estimated_minutes(root: Path, record: str, timed: str) -> str:
    estimate = json.loads((root / record).read_text())
    if estimate["run"] != timed:
        raise ValueError(f"{record}: estimates {estimate['run']}, not {timed} (python -m bench.estimate_without_bf16 "
                         f"{timed} --out {record})")
    return f"{estimate['estimated_total_minutes']:.0f}"


# name -> the value as README prints it, from committed results and params
FACTS: dict[str, Callable[[Path], str]] = {
    "report_psnr_offset": lambda root: f"{REPORT_PSNR_OFFSET_DB:.2f}",
    "msssim_seconds_400": lambda root: _metric_seconds(root, 400, "msssim"),
    "vif_seconds_400": lambda root: _metric_seconds(root, 400, "vif"),
    "default_static_steps": lambda root: str(_param(root, Path("params.yaml"), "train_static.train.steps")),
    "default_minutes": lambda root: _minutes(root, DEFAULT_TIMED),
    "default_minutes_fp32": lambda root: _minutes(root, DEFAULT_TIMED_FP32),
    "lego_minutes": lambda root: _minutes(root, LEGO_TIMED),
    "default_minutes_without_bf16": lambda root: _estimated_minutes(root, DEFAULT_ESTIMATE, DEFAULT_TIMED),
    "lego_minutes_without_bf16": lambda root: _estimated_minutes(root, LEGO_ESTIMATE, LEGO_TIMED),
    "lego_pretrain_steps": lambda root: str(_param(root, LEGO / "params.yaml", "pretrain.train.steps")),
    "default_mask": lambda root: f"`{_delta_masks(root)[0]['mask']}`",
    "default_mask_iou": lambda root: _per_seed([m["iou"] for m in _delta_masks(root)], ".2f"),
    "default_report_mask_iou": lambda root: _per_seed([m["variants"]["report"]["iou"] for m in _delta_masks(root)],
                                                      ".2f"),
    "lego_mask_percent": lambda root: _per_seed([100 * m["mask_fraction"] for m in _delta_masks(root, LEGO)], ".1f"),
    "lego_report_mask_percent": lambda root: _per_seed(
        [100 * m["variants"]["report"]["mask_fraction"] for m in _delta_masks(root, LEGO)], ".1f"),
}


def with_facts(text: str, root: Path = Path("."), facts: dict[str, Callable[[Path], str]] | None = None) -> str:
    """``text`` with every fact marker's value recomputed; an unknown name is a ValueError naming it."""
    facts = FACTS if facts is None else facts

    def fill(match: re.Match) -> str:
        name = match.group(1)
        if name not in facts:
            raise ValueError(f"{README}: unknown fact {name!r} (known: {', '.join(sorted(facts))})")
        return f"<!-- fact:{name} -->{facts[name](root)}<!-- /fact -->"
    return FACT.sub(fill, text)


def read_speed_runs(root: Path = Path(".")) -> list[tuple[str, dict]]:
    return [(label, json.loads((root / path).read_text())) for label, path in SPEED_RUNS if (root / path).is_file()]


def claims_rows(block: str, source: str) -> dict[tuple[str, str], dict[str, str]]:
    """A report's claims table as ``{(section, comparison): {column: cell}}``."""
    lines = [ln for ln in block.splitlines() if ln.startswith("|")]
    if len(lines) < 2:
        raise ValueError(f"{source}: the claims table has no header")
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = {}
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        if len(cells) != len(header):
            raise ValueError(f"{source}: claims row {line!r} has {len(cells)} cells, the header {len(header)}")
        row = dict(zip(header, cells))
        rows[(row["seed"], row["comparison"])] = row
    return rows


def verdict_cell(row: dict[str, str] | None, missing: str) -> str:
    if row is None:
        return missing
    return f"**{row['verdict']}**: {row['ours: paired difference [95 % CI]']}"


def joined_table(default_report: str, lego_report: str | None) -> str:
    """One row per claim of the default report: the seed's figure, then each profile's verdict and difference."""
    default = claims_rows(claims_block(default_report, str(paths.REPORT)), str(paths.REPORT))
    lego = {} if lego_report is None else claims_rows(claims_block(lego_report, str(LEGO_REPORT)), str(LEGO_REPORT))
    missing = "not run (`make repro-lego`)" if lego_report is None else "not in this profile's report"
    lines = [TABLE_BEGIN, "", "| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for key, row in default.items():
        lines.append(f"| {key[0]} | {key[1]} | {row.get(COLUMNS[2], '')} | {verdict_cell(row, '')} | "
                     f"{verdict_cell(lego.get(key), missing)} |")
    return "\n".join([*lines, "", TABLE_END])


def synced(readme: str, default_report: str, lego_report: str | None,
           speed_runs: list[tuple[str, dict]] | None = None, root: Path | None = None) -> str:
    """``readme`` with its claims block replaced by the two reports' joined table, its speed block by the timed
    runs' table (where ``speed_runs`` is given) and its facts recomputed from the results under ``root`` (where
    given)."""
    out = readme.replace(claims_block(readme, str(README)), joined_table(default_report, lego_report))
    if speed_runs is not None:
        out = out.replace(block(out, str(README), SPEED_BEGIN, SPEED_END), speed_table(speed_runs))
    if root is not None:
        out = with_facts(out, root)
    return out


def read_reports(root: Path = Path(".")) -> tuple[str, str | None]:
    lego = root / LEGO_REPORT
    return (root / paths.REPORT).read_text(), lego.read_text() if lego.is_file() else None


if __name__ == "__main__":
    before = README.read_text()
    after = synced(before, *read_reports(), read_speed_runs(), root=Path("."))
    README.write_text(after)
    print(f"{README}: claims table, speed table and facts {'updated' if after != before else 'already current'}")
    sys.exit(0)

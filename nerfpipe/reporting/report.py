"""reports/report.md from the pipeline's tables and metrics: every number in it is read from a file this run wrote,
the report it reproduces (``nerfpipe.reference``) stands beside it, and each of that report's claims gets a verdict
against the spread over seeds (``nerfpipe.verdicts``)."""
from __future__ import annotations

import json
import math
import platform
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from nerfpipe.core.files import read_json
from nerfpipe.evaluation import verdicts
from nerfpipe.evaluation.reference import CLAIMS, SOURCE, TABLE1, TABLE1_NO_PE_DROP_DB
from nerfpipe.image.metrics import PERCEPTUAL, REPORT_PSNR_OFFSET_DB
from nerfpipe.reporting import overview

# ------------------------------------------------------------------------------------------------- formatting

def _fmt(v, digits=2) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, np.integer)):
        return f"{int(v):,}"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "n/a"
    if f.is_integer() and abs(f) >= 100:
        return f"{int(f):,}"
    return f"{f:.{digits}f}"


def markdown_table(df: pd.DataFrame, columns: list[str], digits: dict[str, int] | None = None,
                   pm: tuple[str, ...] = ()) -> str:
    """A markdown table of ``columns``; a column named in ``pm`` is shown as "mean ± std" from ``<col>_std``."""
    digits = digits or {}
    cols = [c for c in columns if c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.to_dict("records"):
        cells = []
        for c in cols:
            cell = _fmt(row[c], digits.get(c, 2))
            std = row.get(f"{c}_std")
            if c in pm and std is not None and not (isinstance(std, float) and math.isnan(std)):
                cell += f" ± {_fmt(std, digits.get(c, 2))}"
            cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ratio_phrase(slow_seconds: float, fast_seconds: float, subject: str = "") -> str:
    """"2.4x faster" when the first time is the larger one, "1.3x slower" otherwise (never "0.8x faster")."""
    if fast_seconds <= 0 or slow_seconds <= 0 or math.isnan(fast_seconds) or math.isnan(slow_seconds):
        return "speed not comparable"
    ratio = slow_seconds / fast_seconds
    word = "faster" if ratio >= 1 else "slower"
    return f"{max(ratio, 1 / ratio):.1f}x {word}{subject}"


def data_summary(image_info: Path, static_info: Path, dynamic_info: Path) -> dict[str, str]:
    """What data this run used, from the files the data stages wrote (not from params)."""
    out = {}
    if image_info.is_file():
        info = json.loads(image_info.read_text())
        out["2D image"] = f"{info['source']} at {info['size']} px"
    for label, path in (("static scene", static_info), ("dynamic scene", dynamic_info)):
        if path.is_file():
            info = json.loads(path.read_text())
            source = info.get("source", "procedural")
            size = info.get("load_resolution", info.get("resolution"))
            out[label] = f"{source} at {size} px"
    return out


# ------------------------------------------------------------------------------------------------- inputs

@dataclass(frozen=True)
class Inputs:
    tables: Path
    metrics: Path
    logs: Path
    figures: Path
    capacity: Path

    def table(self, name: str) -> pd.DataFrame | None:
        path = self.tables / f"{name}.csv"
        return pd.read_csv(path) if path.is_file() else None

    def runs(self, group: str) -> pd.DataFrame:
        """Per-run metrics files of a group as rows."""
        rows = [read_json(p) for p in sorted((self.metrics / group).glob("*.json"))]
        return pd.DataFrame(rows)


def _per_seed(runs: pd.DataFrame, key: str, name_col: str, name: str, metric: str) -> pd.Series:
    sel = runs[runs[name_col] == name]
    return sel.set_index("seed")[metric] if metric in sel else pd.Series(dtype=float)


def _paired(runs: pd.DataFrame, name_col: str, a: str, b: str, metric: str) -> verdicts.Difference:
    sa, sb = _per_seed(runs, "", name_col, a, metric), _per_seed(runs, "", name_col, b, metric)
    seeds = sorted(set(sa.index) & set(sb.index))
    return verdicts.difference(sa.loc[seeds].to_numpy(), sb.loc[seeds].to_numpy(), metric)


def _claim(key: str) -> str:
    c = CLAIMS[key]
    return f"> {c.quote} ({c.section})"


def _line(label: str, verdict: str, diff: verdicts.Difference, metric: str) -> str:
    return f"- {label}: **{verdict}** ({verdicts.fmt(diff, metric)})."


# ------------------------------------------------------------------------------------------------- sections

def ablation_section(inp: Inputs, dpi: int, width: float) -> list[str]:
    t = inp.table("ablation2d")
    if t is None:
        return ["_2D ablation table not found._", ""]
    runs = inp.runs("ablate2d")
    seed = pd.DataFrame([{"name": n, "seed_psnr_report": r.psnr_report, "seed_psnr": r.psnr, "seed_layers": r.layers,
                          "seed_width": r.width, "seed_freqs": r.freqs, "seed_pe": r.pe} for n, r in TABLE1.items()])
    t = t.merge(seed, on="name", how="outer", sort=False)       # every row of the report's table, ran here or not
    for col in ("layers", "width", "freqs", "pe"):
        t[col] = t[col].where(t[col].notna(), t[f"seed_{col}"])
    t["difference"] = t["psnr"] - t["seed_psnr"]
    out = ["## 1. 2D fit: positional-encoding ablation (report Table 1)", "",
           f"Each row is fitted once per seed; PSNR is the mean ± std over seeds. The report's values ("
           f"`{SOURCE}`, Table 1) are in its convention, 10 log10(255^2 / MSE) on [0, 1] data, which is "
           f"{REPORT_PSNR_OFFSET_DB:.2f} dB above the standard PSNR; both are shown, and the difference is ours "
           f"minus the report's in standard PSNR.", "",
           markdown_table(t, ["name", "layers", "width", "freqs", "pe", "params", "seeds", "psnr", "psnr_report",
                              "seed_psnr_report", "seed_psnr", "difference", "ssim", "train_seconds"],
                          {"ssim": 4, "train_seconds": 1, "seed_psnr_report": 2}, pm=("psnr", "ssim")), ""]
    matched = t.dropna(subset=["seed_psnr"])
    if len(matched) >= 2:
        mae = float(np.mean(np.abs(matched["difference"])))
        rank = float(matched["psnr"].rank().corr(matched["seed_psnr"].rank()))
        out += [f"Fidelity to the report's Table 1 over its {len(matched)} rows: mean absolute difference "
                f"**{mae:.2f} dB**, Spearman rank correlation **{rank:.2f}** (1 = the same order). The report does "
                f"not say its image or batch regime; `bench/table1_regimes.py` measures which plausible regime comes "
                f"closest (README).", ""]
        overview.plot_table1_fidelity(matched, inp.figures / "overview" / "table1_fidelity.png", dpi=dpi,
                                      width=width)
        out += ["![Table 1 against the report](figures/overview/table1_fidelity.png)", ""]
    out += [_claim("2d_capacity"), ""]
    if not runs.empty:
        lines = []
        for names, label in ((["l3", "l4", "l5"], "more layers (3 < 4 < 5 at width 1024)"),
                             (["w64", "w256", "l4"], "more width (64 < 256 < 1024 at 4 layers)"),
                             (["f2", "f5", "l4"], "more PE frequencies (2 < 5 < 10)")):
            if not set(names) <= set(runs["config"]):
                continue
            steps = [_paired(runs, "config", b, a, "psnr") for a, b in zip(names, names[1:])]
            lines.append(f"- {label}: **{verdicts.chain(steps)}** (" + "; ".join(
                f"{b} - {a}: {verdicts.fmt(d, 'psnr')}" for (a, b), d in zip(zip(names, names[1:]), steps)) + ").")
        if "nope" in set(runs["config"]):
            others = [c for c in runs["config"].unique() if c != "nope"]
            diffs = {c: _paired(runs, "config", c, "nope", "psnr") for c in others}
            worst = min(diffs, key=lambda c: diffs[c].mean)
            lines.append(f"- no PE is the worst row: **{verdicts.better(diffs[worst])}** (the closest row, "
                         f"`{worst}`, beats no-PE by {verdicts.fmt(diffs[worst], 'psnr')}).")
            if "l4" in diffs:
                drop = diffs["l4"]
                lines.append(f"- the size of the no-PE drop (l4 - nope): {verdicts.fmt(drop, 'psnr')} here, "
                             f"{TABLE1_NO_PE_DROP_DB:.2f} dB in the report.")
        out += ["Verdicts (rule at the top):", "", *lines, ""]
    out += ["![2D reconstructions](figures/ablate2d/recon.png)", "",
            "![2D speed vs accuracy](figures/ablate2d/speed_accuracy.png)", ""]
    return out


def static_section(inp: Inputs) -> list[str]:
    t = inp.table("static")
    if t is None:
        return ["_Static NeRF table not found._", ""]
    runs = inp.runs("static")
    perceptual = [c for c in PERCEPTUAL if c in t]
    out = ["## 2. Static NeRF (report Sec. 3)", "",
           markdown_table(t, ["name", "field", "point_sampler", "seeds", "psnr", "ssim", *perceptual,
                              "psnr_min_view", "params", "steps", "train_seconds", "ms_per_step", "samples_per_ray",
                              "render_seconds_per_view"],
                          {"ssim": 4, "msssim": 4, "vif": 4, "detail": 3, "train_seconds": 0, "ms_per_step": 0,
                           "samples_per_ray": 1, "render_seconds_per_view": 2}, pm=("psnr", "ssim", *perceptual)), ""]
    names = set(runs["name"]) if not runs.empty else set()
    if {"nerf5d", "nerf5d_nope"} <= names:
        d = _paired(runs, "name", "nerf5d", "nerf5d_nope", "psnr")
        out += [_claim("static_pe"), "", _line("5D with PE beats 5D without PE", verdicts.better(d), d, "psnr")]
        if "detail" in runs:
            dd = _paired(runs, "name", "nerf5d", "nerf5d_nope", "detail")
            out.append(_line("... and keeps more detail (detail ratio, 1 = the truth's)", verdicts.better(dd), dd,
                             "detail"))
        out.append("")
    if {"nerf5d", "nerf3d"} <= names:
        d = _paired(runs, "name", "nerf5d", "nerf3d", "psnr")
        out += [_claim("static_dirs"), "",
                _line("no difference between 5D and 3D (the default scene does have a glossy dome)",
                      verdicts.no_difference(d), d, "psnr"), ""]
    out += _point_sampler_lines(t, runs)
    out += _planes_lines(t, runs)
    if "steps" in t:
        lo, hi = int(t["steps"].min()), int(t["steps"].max())
        out += [f"All variants trained {lo if lo == hi else f'{lo}-{hi}'} steps "
                f"({t['train_seconds'].min():.0f}-{t['train_seconds'].max():.0f} s each, mean over seeds), far from "
                f"converged; the comparisons are at equal steps, with the seconds they took beside them.", ""]
    out += ["![training curves](figures/static/curves.png)", "", "![test view](figures/static/views.png)", "",
            "![speed vs accuracy](figures/static/speed_accuracy.png)", "",
            "Turntable of the best variant: [turntable.gif](figures/static/turntable.gif)", ""]
    return out


def _planes_lines(t: pd.DataFrame, runs: pd.DataFrame) -> list[str]:
    """Beyond the report: each feature-plane member against the 5D NeRF, paired by seed, with the cost of each."""
    if runs.empty or "nerf5d" not in set(runs["name"]):
        return []
    names = [n for n in t.loc[t["field"] == "planes", "name"] if n in set(runs["name"])]
    base = t[t["name"] == "nerf5d"].iloc[0]
    out = []
    for name in names:
        p = t[t["name"] == name].iloc[0]
        out += [f"(beyond the report) `{name}`, K-Planes-style feature planes with two small MLPs instead of PE and "
                f"a trunk (`train_static.variants.{name}`), against the 5D NeRF, the same seeds and steps: "
                f"{int(p['params']):,} vs {int(base['params']):,} parameters, {p['train_seconds']:.0f} vs "
                f"{base['train_seconds']:.0f} s of training "
                f"({ratio_phrase(base['train_seconds'], p['train_seconds'])}).", ""]
        for metric, label in (("psnr", "PSNR"), ("ssim", "SSIM"), ("detail", "detail ratio")):
            if metric in runs:
                d = _paired(runs, "name", name, "nerf5d", metric)
                out.append(_line(f"`{name}` beats the 5D NeRF in {label}", verdicts.better(d), d, metric))
        out.append("")
    return out


def _point_sampler_lines(t: pd.DataFrame, runs: pd.DataFrame) -> list[str]:
    """Occupancy-grid vs hierarchical sampling of the same field (variants differing only in the sampler)."""
    if "point_sampler" not in t or t["point_sampler"].nunique() < 2:
        return []
    out = ["Point sampling, occupancy grid (empty-space skipping, nerfpipe's default) vs the report's stratified + "
           "hierarchical, at equal steps:", ""]
    occ, hier = t[t["point_sampler"] == "occupancy"], t[t["point_sampler"] == "hierarchical"]
    for _, h in hier.iterrows():
        same = occ[occ["field"] == h["field"]]
        if same.empty:
            continue
        o = same.iloc[0]
        d = _paired(runs, "name", o["name"], h["name"], "psnr") if not runs.empty else None
        diff = verdicts.fmt(d, "psnr") if d is not None else f"{o['psnr'] - h['psnr']:+.2f} dB"
        out.append(f"- `{o['name']}` (occupancy) vs `{h['name']}` (hierarchical): {o['psnr']:.2f} vs "
                   f"{h['psnr']:.2f} dB ({diff}), {o['train_seconds']:.0f} vs {h['train_seconds']:.0f} s of training "
                   f"({ratio_phrase(h['train_seconds'], o['train_seconds'])}), {o['samples_per_ray']:.1f} vs "
                   f"{h['samples_per_ray']:.0f} network queries per ray, {o['render_seconds_per_view']:.2f} vs "
                   f"{h['render_seconds_per_view']:.2f} s per rendered view.")
    return out + [""]


def dynamic_section(inp: Inputs) -> list[str]:
    t = inp.table("pretrain")
    if t is None:
        return ["_Dynamic pretrain table not found._", ""]
    runs = inp.runs("pretrain")
    perceptual = [c for c in PERCEPTUAL if c in t]
    out = ["## 3. Dynamic NeRF pretraining: T-NeRF and D-NeRF (report Sec. 4)", "",
           "Moving and static pixels come from the procedural scene's ground-truth motion masks.", "",
           markdown_table(t, ["name", "field", "seeds", "psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving",
                              *perceptual, "params", "steps", "train_seconds", "ms_per_step", "samples_per_ray"],
                          {"ssim": 4, "ssim_moving": 4, "msssim": 4, "vif": 4, "detail": 3, "train_seconds": 0,
                           "ms_per_step": 0, "samples_per_ray": 1},
                          pm=("psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving", *perceptual)), ""]
    if not runs.empty and {"tnerf", "dnerf"} <= set(runs["name"]):
        out += [_claim("dynamic"), ""]
        for metric, label in (("psnr", "T-NeRF beats D-NeRF in PSNR"), ("ssim", "... and in SSIM"),
                              ("psnr_moving", "on the moving pixels (PSNR)"),
                              ("psnr_static", "on the static pixels (PSNR)")):
            if metric in runs:
                d = _paired(runs, "name", "tnerf", "dnerf", metric)
                out.append(_line(label, verdicts.better(d), d, metric))
        out += ["", "The report judged this on the real D-NeRF lego; the procedural scene's arm moves more than "
                    "lego's shovel, which is where a deformation field should help.", ""]
        out += _dnerf_variant_lines(t, runs)
    out += ["![training curves](figures/pretrain/curves.png)", "", "![test frame](figures/pretrain/views.png)", "",
            "![speed vs accuracy](figures/pretrain/speed_accuracy.png)", "",
            "Time sweeps from a fixed camera: "
            + ", ".join(f"[{n}](figures/pretrain/{n}_time.gif)" for n in t["name"]), ""]
    return out


def _dnerf_variant_lines(table: pd.DataFrame, runs: pd.DataFrame) -> list[str]:
    """Every other D-NeRF member (e.g. fewer time frequencies) against the report's ``dnerf`` and T-NeRF, paired
    by seed."""
    trained = set(runs["name"])
    variants = [n for n in table.loc[table["field"] == "dnerf", "name"] if n != "dnerf" and n in trained]
    out = []
    for name in variants:
        out.append(f"`{name}` (a D-NeRF with the knobs of `pretrain.models.{name}`) against the report's D-NeRF "
                   f"(`dnerf`) and T-NeRF, the same seeds:")
        out.append("")
        for other, verb in (("dnerf", "beats the report's D-NeRF"), ("tnerf", "beats T-NeRF")):
            for metric, label in (("psnr", "PSNR"), ("ssim", "SSIM"), ("psnr_moving", "moving-pixel PSNR")):
                if metric in runs:
                    d = _paired(runs, "name", name, other, metric)
                    out.append(_line(f"`{name}` {verb} in {label}", verdicts.better(d), d, metric))
        out.append("")
    return out


def _ft_runs(inp: Inputs) -> pd.DataFrame:
    """One row per fine-tuning run at its last evaluation, with its perceptual metrics."""
    rows = []
    for path in overview.finetune_runs(inp.metrics):
        m = read_json(path)
        m.update({k: v for k, v in read_json(inp.metrics / "finetune_perceptual" / path.name).items() if k != "steps"})
        m["name"] = f"{m['model']}-{m['sampler']}"
        rows.append(m)
    return pd.DataFrame(rows)


def finetune_section(inp: Inputs) -> list[str]:
    t = inp.table("finetune")
    if t is None:
        return ["_Fine-tuning table not found._", ""]
    runs = _ft_runs(inp)
    perceptual = [c for c in ("msssim", "vif", "detail", "msssim_moving", "detail_moving") if c in t]
    out = ["## 4. Guided ray sampling: MSE-patch and delta-guided fine-tuning (report Secs. 5-6)", "",
           "Every run continues the pretrained model of its seed (weights, optimiser state, occupancy grid and step) "
           "with the same rays per step, learning-rate schedule and evaluation frames; only the pixel sampler "
           "differs. `*_vs_uniform` is the paired difference to the uniform run of the same model and seed.", "",
           markdown_table(t, ["model", "sampler", "step", "seeds", "psnr", "ssim", "psnr_moving", "ssim_moving",
                              *perceptual, "psnr_vs_uniform", "ssim_vs_uniform", "psnr_moving_vs_uniform",
                              "train_seconds", "sampler_seconds", "map_seconds", "fallbacks"],
                          {"ssim": 4, "ssim_moving": 4, "msssim": 4, "vif": 4, "detail": 3, "msssim_moving": 4,
                           "detail_moving": 3, "ssim_vs_uniform": 4, "train_seconds": 0, "sampler_seconds": 1,
                           "map_seconds": 1},
                          pm=("psnr", "ssim", "psnr_moving", "ssim_moving", *perceptual, "psnr_vs_uniform",
                              "ssim_vs_uniform", "psnr_moving_vs_uniform")), ""]
    uni = t[t["sampler"] == "uniform"]
    for model, grp in uni.groupby("model"):
        first, last = grp.sort_values("step").iloc[0], grp.sort_values("step").iloc[-1]
        out.append(f"- uniform {model} from step {int(first['step'])} to {int(last['step'])}: "
                   f"{first['psnr']:.2f} -> {last['psnr']:.2f} dB ({last['psnr'] - first['psnr']:+.2f} dB): the "
                   f"comparison is {'not ' if last['psnr'] > first['psnr'] else ''}made on a plateau.")
    out.append("")
    delta = inp.runs("weightmaps")
    if not delta.empty and "iou" in delta:
        out += ["The delta-guided mask (the D-NeRF deformation summed along each training ray, thresholded) against "
                "the ground-truth moving pixels of the training frames:", "",
                markdown_table(delta, ["seed", "method", "threshold", "mask_fraction", "iou", "precision", "recall",
                                       "map_seconds"],
                               {"threshold": 3, "mask_fraction": 4, "iou": 3, "precision": 3, "recall": 3,
                                "map_seconds": 1}), ""]
    if not runs.empty:
        out += _sampler_claims(runs)
    out += ["![curves](figures/finetune/curves.png)", "",
            "![MSE weight map](figures/weightmaps/mse-0.png)", "", "![delta map](figures/weightmaps/delta-0.png)", ""]
    for model in dict.fromkeys(t["model"]):
        out += [f"![{model} frames](figures/finetune/{model}_frames.png)", "",
                f"![{model} crops](figures/finetune/{model}_crops.png)", ""]
    return out


def _sampler_claims(runs: pd.DataFrame) -> list[str]:
    out = []
    names = set(runs["name"])
    if {"dnerf-mse", "dnerf-uniform"} <= names:
        d = _paired(runs, "name", "dnerf-mse", "dnerf-uniform", "psnr")
        out += [_claim("mse_psnr"), "", _line("the MSE sampler's PSNR is lower than uniform's", verdicts.worse(d), d,
                                             "psnr"), ""]
        out += [_claim("mse_detail"), ""]
        for metric, label in (("detail", "more detail on whole frames (detail ratio)"),
                              ("msssim", "higher MS-SSIM"), ("vif", "higher VIF")):
            if metric in runs:
                dm = _paired(runs, "name", "dnerf-mse", "dnerf-uniform", metric)
                out.append(_line(f"the MSE sampler gives {label}", verdicts.better(dm), dm, metric))
        out.append("")
    if {"tnerf-delta", "tnerf-uniform"} <= names:
        out += [_claim("delta_psnr"), ""]
        for metric, label in (("psnr", "higher PSNR"), ("ssim", "higher SSIM")):
            d = _paired(runs, "name", "tnerf-delta", "tnerf-uniform", metric)
            extra = " (the report: +0.2 dB)" if metric == "psnr" else ""
            out.append(_line(f"the delta sampler gives {label}{extra}", verdicts.better(d), d, metric))
        out += ["", _claim("delta_sharper"), ""]
        for metric, label in (("psnr_moving", "higher PSNR on the moving pixels"),
                              ("detail_moving", "more detail on the moving pixels (detail ratio)"),
                              ("msssim_moving", "higher MS-SSIM around the moving part")):
            if metric in runs:
                d = _paired(runs, "name", "tnerf-delta", "tnerf-uniform", metric)
                out.append(_line(f"the delta sampler gives {label}", verdicts.better(d), d, metric))
        out.append("")
    return out


MEMORY_BUDGET_MB = 2048


def memory_table(metrics_dir: Path) -> pd.DataFrame:
    """Per metrics group, the largest peak resident memory any of its runs recorded (``*peak_rss_mb`` keys: the
    stage's whole process, data and rendering included) and which run and phase it was."""
    rows = []
    for group in sorted(p for p in metrics_dir.iterdir() if p.is_dir()):
        peaks = [(v, f.stem, k) for f in sorted(group.glob("*.json")) for k, v in read_json(f).items()
                 if k.endswith("peak_rss_mb") and isinstance(v, (int, float)) and not math.isnan(v)]
        if peaks:
            mb, run, key = max(peaks)
            rows.append({"group": group.name, "runs": len({p[1] for p in peaks}), "peak_rss_mb": mb, "run": run,
                         "phase": key.removesuffix("peak_rss_mb").rstrip("_") or "run"})
    return pd.DataFrame(rows)


def memory_lines(inp: Inputs) -> list[str]:
    table = memory_table(inp.metrics)
    if table.empty:
        return []
    worst = table.loc[table["peak_rss_mb"].idxmax()]
    verdict = "within" if worst["peak_rss_mb"] <= MEMORY_BUDGET_MB else "over"
    return ["Peak resident memory of each stage's process (its metrics' `*peak_rss_mb`), the largest run per "
            f"group: the largest, {worst['peak_rss_mb']:.0f} MB ({worst['group']} {worst['run']}), is {verdict} "
            f"the {MEMORY_BUDGET_MB} MB budget.", "",
            markdown_table(table, ["group", "runs", "peak_rss_mb", "run", "phase"], {"peak_rss_mb": 0}), ""]


def speed_section(inp: Inputs, levels: tuple[float, ...], dpi: int, width: float) -> list[str]:
    runs = overview.collect_runs(inp.metrics)
    if runs.empty:
        return []
    overview.plot_speed_accuracy(runs, inp.figures / "overview" / "speed_accuracy.png", dpi=dpi, width=width)
    logs = {}
    for stage, group, runs_group in (("ablate2d", "2D", "2D fit (Table 1)"), ("train_static", "static", "static NeRF"),
                                     ("pretrain", "pretrain", "dynamic pretrain")):
        current = set(runs.loc[runs["group"] == runs_group, "run"])     # not the logs of removed members
        for d in sorted((inp.logs / stage).glob("*")):
            if d.name in current:
                logs.setdefault(f"{group}: {d.name.rsplit('-', 1)[0]}", []).append(d)
    table = overview.time_to_psnr(logs, levels)
    return ["## 5. Speed against accuracy, across the pipeline", "",
            "Every trained run: mean training seconds (log axis) against mean test PSNR, one marker per experiment, "
            "with each experiment's Pareto front. The 2D fit scores the fitted image, the NeRFs their held-out "
            "views; compare within an experiment.", "", "![speed vs accuracy](figures/overview/speed_accuracy.png)",
            "", "Seconds of training until the logged PSNR (held-out views; the fitted image for the 2D fit) first "
            "reached each level, mean over the seeds that reached it:", "",
            markdown_table(table, list(table.columns)), "", *memory_lines(inp)]


def stability_section(inp: Inputs) -> list[str]:
    out = ["## 6. Stability: where methods fail", ""]
    probes = inp.runs("stability")
    if not probes.empty:
        probes = probes.sort_values(["group", "member", "lr_scale"])
        out += ["Short runs (`stability`) of each member with its learning rate (and final rate) multiplied: "
                "**diverged** = a non-finite loss (the step is given), **collapsed** = the held-out views render "
                "only the background (mean opacity below the threshold), **stalled** = less than the threshold above "
                "an empty field's PSNR.", "",
                markdown_table(probes, ["member", "group", "lr_scale", "lr", "steps", "outcome", "diverged_at",
                                        "final_val_psnr", "background_psnr", "final_val_opacity", "grid_fallbacks"],
                               {"lr": 4, "final_val_opacity": 3}), ""]
    lines = []
    for group in ("static", "pretrain"):
        runs = inp.runs(group)
        if runs.empty:
            continue
        for name, grp in runs.groupby("name"):
            spread = grp["psnr"].std(ddof=1) if len(grp) > 1 else math.nan
            collapsed = int((grp.get("final_val_opacity", pd.Series(dtype=float)) < 0.01).sum())
            fallbacks = int(grp.get("grid_fallbacks", pd.Series([0])).fillna(0).sum())
            lines.append({"run group": group, "method": name, "seeds": len(grp), "psnr_spread": spread,
                          "worst_view_psnr": grp["psnr_min_view"].min(), "collapsed_runs": collapsed,
                          "grid_fallbacks": fallbacks})
    ft = _ft_runs(inp)
    if not ft.empty:
        for name, grp in ft.groupby("name"):
            lines.append({"run group": "finetune", "method": name, "seeds": len(grp),
                          "psnr_spread": grp["psnr"].std(ddof=1) if len(grp) > 1 else math.nan,
                          "sampler_fallbacks": int(grp["sampler_fallback"].notna().sum())})
    if lines:
        out += ["The default runs: the spread over seeds (sample std of test PSNR), the worst single test view, "
                "runs that collapsed, occupancy-grid updates that found no density anywhere (the grid was kept "
                "full), and pixel samplers that fell back to uniform (an empty or full mask, a map that could not "
                "guide):", "",
                markdown_table(pd.DataFrame(lines), ["run group", "method", "seeds", "psnr_spread", "worst_view_psnr",
                                                     "collapsed_runs", "grid_fallbacks", "sampler_fallbacks"]), ""]
    out += ["Failure gallery: the worst test view of each method beside its ground truth.", "",
            "![static failures](figures/static/failures.png)", "", "![dynamic failures](figures/pretrain/failures.png)",
            ""]
    return out


def capacity_section(inp: Inputs) -> list[str]:
    t = inp.table("capacity")
    if t is None:
        return []
    out = ["## 7. Right-sizing: no bigger a model than a scene needs", "",
           f"Every candidate size trained {int(t['steps'].iloc[0])} steps from the same seed (`capacity` stages) and "
           f"was scored on all validation views (model selection never sees the test views). The choice is the candidate with the fewest parameters whose PSNR is "
           f"within the tolerance of the best; a training member `{{model: auto}}` trains it.", "",
           markdown_table(t, ["group", "candidate", "chosen", "params", "psnr", "ssim", "train_seconds",
                              "ms_per_step", "samples_per_ray", "render_seconds_per_view"],
                          {"ssim": 4, "train_seconds": 1, "ms_per_step": 1, "samples_per_ray": 1,
                           "render_seconds_per_view": 2}), ""]
    for group, grp in t.groupby("group", sort=False):
        path = inp.capacity / f"{group}.json"
        if not path.is_file():
            continue
        choice = read_json(path)
        pick = grp[grp["candidate"] == choice["choice"]].iloc[0]
        line = (f"- {group}: **{choice['choice']}** ({int(pick['params']):,} parameters, {pick['psnr']:.2f} dB, "
                f"within {choice['tolerance_db']:g} dB of the best, `{choice['best']}`)")
        if "default" in set(grp["candidate"]) and choice["choice"] != "default":
            d = grp[grp["candidate"] == "default"].iloc[0]
            line += (f"; the default size has {int(d['params']):,} parameters and scored {d['psnr']:.2f} dB "
                     f"({pick['psnr'] - d['psnr']:+.2f} dB for the choice, {d['params'] / pick['params']:.1f}x "
                     f"fewer parameters)")
        out.append(line + ".")
    out += ["", "A short budget favours small models (they converge first); the choice answers \"what this budget "
            "needs\", not what a long run would.", "", "![capacity](figures/capacity/capacity.png)", ""]
    return out


def sweep_section(inp: Inputs) -> list[str]:
    """Tables of the experiment sweeps run with ``make sweep`` (``nerfpipe.sweeps``), where any exist."""
    paths = sorted(inp.tables.glob("sweep_*.csv"))
    if not paths:
        return []
    out = ["## 8. Sweeps (DVC experiments)", "",
           "Each row is one `dvc exp` experiment of a sweep of `sweeps.yaml` (`make sweep NAME=...`); scores are the "
           "fine-tuning runs' metrics at their last evaluation step, mean over seeds.", ""]
    for path in paths:
        t = pd.read_csv(path)
        out += [f"### {path.stem.removeprefix('sweep_')}", "",
                markdown_table(t, list(t.columns), {c: 4 for c in t.columns if c.endswith(".ssim")}), ""]
    return out


def build_report(inp: Inputs, data: dict[str, str], *, psnr_levels: tuple[float, ...] = (15.0, 18.0, 20.0, 22.0),
                 dpi: int = 110, width: float = 9.0) -> str:
    import torch

    from nerfpipe.core.runtime import pick_device, resolve_precision
    auto = resolve_precision("auto", pick_device())
    device = ("CUDA: " + torch.cuda.get_device_name(0) if torch.cuda.is_available()
              else f"CPU ({platform.processor() or platform.machine()}, {torch.get_num_threads()} threads)")
    lines = ["# nerfpipe report", "",
             "Generated by the `report` stage from the tables and metrics of this `dvc repro`; every number below is "
             "read from `reports/tables/` and `metrics/`. Times are wall-clock seconds of the training loops on "
             f"{device}, torch {torch.__version__}. `precision: auto` resolves to {auto} on this machine (bf16 only "
             "where matmuls run natively in it: AMX, avx512_bf16 or CUDA); each run's metrics record the precision "
             "it trained with.", "",
             "Data: " + "; ".join(f"{k}: {v}" for k, v in data.items()) + ".", "",
             f"**How verdicts are reached.** {verdicts.RULE}", "",
             "![scenes](figures/scenes.png)", ""]
    for section in (ablation_section(inp, dpi, width), static_section(inp), dynamic_section(inp), finetune_section(inp),
                    speed_section(inp, psnr_levels, dpi, width), stability_section(inp),
                    capacity_section(inp), sweep_section(inp)):
        lines += section
    return "\n".join(lines) + "\n"

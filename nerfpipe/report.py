"""reports/report.md from the pipeline's tables: every number in it is read from a table this run wrote, and
every finding of the original report is checked against them and said to hold or not."""
from __future__ import annotations

import json
import math
import platform
from pathlib import Path

import pandas as pd
import torch

from .metrics import REPORT_PSNR_OFFSET_DB


def _fmt(v, digits=2) -> str:
    if isinstance(v, (bool,)) or v is None:
        return str(v)
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return f"{v:,}"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "n/a"
    if f.is_integer() and abs(f) >= 100:
        return f"{int(f):,}"
    return f"{f:.{digits}f}"


def markdown_table(df: pd.DataFrame, columns: list[str], digits: dict[str, int] | None = None) -> str:
    digits = digits or {}
    cols = [c for c in columns if c in df.columns]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in df.to_dict("records"):
        lines.append("| " + " | ".join(_fmt(row[c], digits.get(c, 2)) for c in cols) + " |")
    return "\n".join(lines)


# Differences below this are within run-to-run noise of these short trainings: called a tie, not a win.
TIE_DB = 0.1


def _verdict(ok: bool) -> str:
    return "holds" if ok else "does NOT hold"


def _compare(gain_db: float, better: str, worse: str) -> str:
    if abs(gain_db) < TIE_DB:
        return f"no measurable difference (|{gain_db:+.2f}| dB < {TIE_DB} dB)"
    return f"{better if gain_db > 0 else worse} ({gain_db:+.2f} dB)"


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


def _ablation_section(path: Path) -> list[str]:
    if not path.is_file():
        return ["_2D ablation table not found._"]
    t = pd.read_csv(path)
    by = t.set_index("name")["psnr"]
    out = ["## 1. 2D fit: positional-encoding ablation (report Table 1)", "",
           f"Standard PSNR (peak 1) and the report's convention (peak 255 on [0, 1] data, +{REPORT_PSNR_OFFSET_DB:.2f} dB).", "",
           markdown_table(t, ["name", "layers", "width", "freqs", "pe", "params", "seeds", "psnr", "psnr_std",
                              "psnr_report", "ssim", "train_seconds"], {"ssim": 4, "train_seconds": 1}), ""]
    checks = []

    def chain(names, label):
        if all(n in by for n in names):
            vals = [by[n] for n in names]
            ok = all(a < b for a, b in zip(vals, vals[1:]))
            checks.append(f"- {label}: " + " < ".join(f"{n} {by[n]:.2f}" for n in names) + f" dB — {_verdict(ok)}.")

    chain(["l3", "l4", "l5"], "More layers is better (3 < 4 < 5 at width 1024)")
    chain(["w64", "w256", "l4"], "More width is better (64 < 256 < 1024 at 4 layers)")
    chain(["f2", "f5", "l4"], "More PE frequencies are better (2 < 5 < 10)")
    if "nope" in by:
        worst = by.idxmin()
        checks.append(f"- No PE is worst: the lowest PSNR is `{worst}` ({by[worst]:.2f} dB); no-PE has {by['nope']:.2f} dB"
                      f" — {_verdict(worst == 'nope')}.")
    if checks:
        out += ["Orderings claimed by the report, checked on this run:", "", *checks, ""]
    if "train_seconds" in t:
        fastest = t.loc[t["train_seconds"].idxmin()]
        best = t.loc[t["psnr"].idxmax()]
        out += [f"Speed vs accuracy: the best config `{best['name']}` ({best['psnr']:.2f} dB) took "
                f"{best['train_seconds']:.1f} s; the fastest `{fastest['name']}` took {fastest['train_seconds']:.1f} s "
                f"for {fastest['psnr']:.2f} dB.", "",
                "![2D reconstructions](figures/ablate2d/recon.png)", "",
                "![2D speed vs accuracy](figures/ablate2d/speed_accuracy.png)", ""]
    return out


def _static_section(path: Path) -> list[str]:
    if not path.is_file():
        return ["_Static NeRF table not found._"]
    t = pd.read_csv(path)
    by = t.set_index("name")["psnr"]
    out = ["## 2. Static NeRF (report Sec. 3)", "",
           markdown_table(t, ["name", "field", "point_sampler", "seeds", "psnr", "psnr_std", "ssim", "psnr_min_view",
                              "params", "steps", "train_seconds", "ms_per_step", "samples_per_ray",
                              "render_seconds_per_view"],
                          {"ssim": 4, "train_seconds": 0, "ms_per_step": 0, "samples_per_ray": 1,
                           "render_seconds_per_view": 2}), ""]
    if {"nerf5d", "nerf5d_nope", "nerf3d"} <= set(by.index):
        pe_gain = by["nerf5d"] - by["nerf5d_nope"]
        dir_gain = by["nerf5d"] - by["nerf3d"]
        out += ["Findings of the report, checked on this run:", "",
                f"- PE matters most: 5D with PE vs without PE: {pe_gain:+.2f} dB; 5D vs 3D (directions): "
                f"{dir_gain:+.2f} dB — {_verdict(pe_gain > abs(dir_gain))}.",
                f"- Directions: the default scene has a glossy (Blinn-Phong) dome, so view dependence exists; "
                f"5D vs 3D: " + _compare(dir_gain, "directions help", "directions hurt") + ".", ""]
    out += _sampler_findings(t)
    if "steps" in t:
        lo, hi = int(t["steps"].min()), int(t["steps"].max())
        out += [f"All variants trained {lo if lo == hi else f'{lo}-{hi}'} steps "
                f"({t['train_seconds'].min():.0f}-{t['train_seconds'].max():.0f} s each), far from converged; the "
                f"comparisons are at equal steps, with the seconds they took beside them.", ""]
    out += ["![training curves](figures/static/curves.png)", "", "![test view](figures/static/views.png)", "",
            "![speed vs accuracy](figures/static/speed_accuracy.png)", "",
            "Turntable of the best variant: [turntable.gif](figures/static/turntable.gif)", ""]
    return out


def _sampler_findings(t: pd.DataFrame) -> list[str]:
    """Occupancy-grid vs hierarchical sampling of the same field (variants differing only in the sampler)."""
    if "point_sampler" not in t or t["point_sampler"].nunique() < 2:
        return []
    out = ["Point sampling, occupancy grid (empty-space skipping) vs the report's stratified + hierarchical:", ""]
    occ, hier = t[t["point_sampler"] == "occupancy"], t[t["point_sampler"] == "hierarchical"]
    for _, h in hier.iterrows():
        same = occ[occ["field"] == h["field"]]
        if same.empty:
            continue
        o = same.iloc[0]
        out.append(f"- `{o['name']}` (occupancy) vs `{h['name']}` (hierarchical), same field and steps: "
                   f"{o['psnr']:.2f} vs {h['psnr']:.2f} dB ({o['psnr'] - h['psnr']:+.2f} dB), "
                   f"{o['train_seconds']:.0f} vs {h['train_seconds']:.0f} s of training "
                   f"({ratio_phrase(h['train_seconds'], o['train_seconds'])}), "
                   f"{o['samples_per_ray']:.1f} vs {h['samples_per_ray']:.0f} network queries per ray, "
                   f"{o['render_seconds_per_view']:.2f} vs {h['render_seconds_per_view']:.2f} s per rendered view.")
    return out + [""]


def _dynamic_section(path: Path) -> list[str]:
    if not path.is_file():
        return ["_Dynamic pretrain table not found._"]
    t = pd.read_csv(path)
    out = ["## 3. Dynamic NeRF pretraining: T-NeRF and D-NeRF (report Sec. 4)", "",
           markdown_table(t, ["name", "field", "point_sampler", "seeds", "psnr", "psnr_std", "ssim", "psnr_moving",
                              "psnr_static", "ssim_moving", "ssim_static", "params", "steps", "train_seconds",
                              "ms_per_step", "samples_per_ray"],
                          {"ssim": 4, "ssim_moving": 4, "ssim_static": 4, "train_seconds": 0, "ms_per_step": 0,
                           "samples_per_ray": 1}), ""]
    by = t.set_index("name")
    if {"tnerf", "dnerf"} <= set(by.index):
        lines = []
        for col, label in (("psnr", "whole frames"), ("psnr_moving", "moving pixels"), ("psnr_static", "static pixels")):
            if col in by and not (math.isnan(by.loc["tnerf", col]) or math.isnan(by.loc["dnerf", col])):
                gain = by.loc["tnerf", col] - by.loc["dnerf", col]
                lines.append(f"- {label}: T-NeRF {by.loc['tnerf', col]:.2f} dB, D-NeRF {by.loc['dnerf', col]:.2f} dB "
                             f"— " + _compare(gain, "T-NeRF wins", "D-NeRF wins") + ".")
        gain = by.loc["tnerf", "psnr"] - by.loc["dnerf", "psnr"]
        verdict = "tie at this budget" if abs(gain) < TIE_DB else _verdict(gain > 0)
        out += ["Which model wins where (moving/static from the procedural scene's ground-truth masks):", "", *lines, "",
                f"The report found T-NeRF better than D-NeRF on lego: {verdict} here ({gain:+.2f} dB).", ""]
    out += ["![training curves](figures/pretrain/curves.png)", "", "![test frame](figures/pretrain/views.png)", "",
            "![speed vs accuracy](figures/pretrain/speed_accuracy.png)", "",
            "Time sweeps from a fixed camera: "
            + ", ".join(f"[{n}](figures/pretrain/{n}_time.gif)" for n in t["name"]), ""]
    return out


def build_report(tables: Path, data_summary: dict[str, str]) -> str:
    device = "CUDA: " + torch.cuda.get_device_name(0) if torch.cuda.is_available() else f"CPU ({platform.processor() or platform.machine()}, {torch.get_num_threads()} threads)"
    lines = ["# nerfpipe report", "",
             "Generated by the `report` stage from the tables of this `dvc repro`; every number below is read from "
             "`reports/tables/` and `metrics/`. Times are wall-clock seconds of the training loops on "
             f"{device}, torch {torch.__version__}.", "",
             "Data: " + "; ".join(f"{k}: {v}" for k, v in data_summary.items()) + ".", "",
             "![scenes](figures/scenes.png)", ""]
    lines += _ablation_section(tables / "ablation2d.csv")
    lines += _static_section(tables / "static.csv")
    lines += _dynamic_section(tables / "pretrain.csv")
    return "\n".join(lines) + "\n"

"""The sections of reports/report.md, in order (:data:`SECTIONS`): each reads the tables and per-run metrics it
needs from :class:`~nerfpipe.reporting.inputs.Inputs`, renders the seed report's claims that belong to it
(:mod:`.claims`) and links its figures."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from nerfpipe.config.report import ReportConfig
from nerfpipe.core.files import read_json
from nerfpipe.evaluation import verdicts
from nerfpipe.evaluation.claims import CLAIMS, Check, paired
from nerfpipe.evaluation.reference import SOURCE, TABLE1, TABLE1_NO_PE_DROP_DB
from nerfpipe.image.metrics import METRICS, REPORT_PSNR_OFFSET_DB, perceptual_names
from nerfpipe.nerf.fields import FIELDS
from nerfpipe.reporting import overview
from nerfpipe.reporting.claims import check_line, quote, render_claim
from nerfpipe.reporting.inputs import Inputs
from nerfpipe.reporting.markdown import markdown_table, ratio_phrase


def _line(label: str, verdict: str, diff: verdicts.Difference, metric: str) -> str:
    return f"- {label}: **{verdict}** ({verdicts.fmt(diff, metric)})."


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
    out = [f"Each row is fitted once per seed; PSNR is the mean ± std over seeds. The report's values ("
           f"`{SOURCE}` beside the checkout, Table 1) are in its convention, 10 log10(255^2 / MSE) on [0, 1] data, which is "
           f"{REPORT_PSNR_OFFSET_DB:.2f} dB above the standard PSNR; both are shown, and the difference is ours "
           f"minus the report's in standard PSNR.", "",
           markdown_table(t, ["name", "layers", "width", "freqs", "pe", "seeds", "psnr", "seed_psnr", "difference",
                              "psnr_report", "seed_psnr_report"], pm=("psnr",)), "",
           "Their SSIM and cost:", "",
           markdown_table(t, ["name", "params", "ssim", "train_seconds"], {"train_seconds": 1}, pm=("ssim",)), ""]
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
    out += ["Verdicts (rule at the top):", "", *render_claim(CLAIMS["2d_capacity"], runs)]
    if {"l4", "nope"} <= set(runs.get("config", ())):
        drop = paired(runs, "ablate2d", "l4", "nope", "psnr")
        out += [quote(CLAIMS["2d_no_pe"]), "", f"- the size of the no-PE drop (l4 - nope): {verdicts.fmt(drop, 'psnr')} "
                f"here, {TABLE1_NO_PE_DROP_DB:.2f} dB in the report.", ""]
    out += ["![2D reconstructions](figures/ablate2d/recon.png)", "",
            "![2D speed vs accuracy](figures/ablate2d/speed_accuracy.png)", ""]
    return out


def stopped_lines(runs: pd.DataFrame) -> list[str]:
    """One line per run that stopped early because its field collapsed (``train.stop_collapsed_after``)."""
    if "stopped_at" not in runs or runs.empty:
        return []
    stopped = runs[runs["stopped_at"].fillna(0) > 0]
    return [f"- {r['name']} seed {int(r['seed'])} collapsed (held-out opacity {r['final_val_opacity']:.4f}): stopped "
            f"at step {int(r['stopped_at'])} of {int(r['steps'])} (`nerf.train.stop_collapsed_after`); its scores are "
            f"those of a background-only render." for _, r in stopped.iterrows()] + ([""] if len(stopped) else [])


def static_section(inp: Inputs) -> list[str]:
    t = inp.table("static")
    if t is None:
        return ["_Static NeRF table not found._", ""]
    runs = inp.runs("static")
    perceptual = [c for c in perceptual_names() if c in t]
    out = [markdown_table(t, ["name", "seeds", "psnr", "ssim", *perceptual, "psnr_min_view"],
                          pm=("psnr", "ssim", *perceptual)), "",
           "Their cost (field, point sampler, parameters, training and rendering):", "",
           markdown_table(t, ["name", "field", "point_sampler", "params", "steps", "train_seconds", "ms_per_step",
                              "samples_per_ray", "render_seconds_per_view"],
                          {"train_seconds": 0, "ms_per_step": 0, "samples_per_ray": 1, "render_seconds_per_view": 2}),
           ""]
    out += stopped_lines(runs)
    out += render_claim(CLAIMS["static_pe"], runs) + render_claim(CLAIMS["static_dirs"], runs)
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
                d = paired(runs, "static", name, "nerf5d", metric)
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
        d = paired(runs, "static", o["name"], h["name"], "psnr") if not runs.empty else None
        diff = verdicts.fmt(d, "psnr") if d is not None else f"{o['psnr'] - h['psnr']:+.2f} dB"
        out.append(f"- `{o['name']}` (occupancy) vs `{h['name']}` (hierarchical): {o['psnr']:.2f} vs "
                   f"{h['psnr']:.2f} dB ({diff}), {o['train_seconds']:.0f} vs {h['train_seconds']:.0f} s of training "
                   f"({ratio_phrase(h['train_seconds'], o['train_seconds'])}), {o['samples_per_ray']:.1f} vs "
                   f"{h['samples_per_ray']:.0f} network queries per ray, {o['render_seconds_per_view']:.2f} vs "
                   f"{h['render_seconds_per_view']:.2f} s per rendered view.")
    return out + [""]


def dynamic_section(inp: Inputs, moving_floor_db: float | None = None) -> list[str]:
    t = inp.table("pretrain")
    if t is None:
        return ["_Dynamic pretrain table not found._", ""]
    runs = inp.runs("pretrain")
    perceptual = [c for c in perceptual_names() if c in t]
    masks = ("Moving and static pixels come from the procedural scene's ground-truth motion masks." if "psnr_moving" in t
             else "These frames carry no motion masks: whole frames only.")
    out = [masks, "",
           markdown_table(t, ["name", "seeds", "psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving"],
                          pm=("psnr", "ssim", "psnr_moving", "psnr_static", "ssim_moving")), ""]
    if perceptual:
        out += ["Perceptual and detail scores:", "", markdown_table(t, ["name", *perceptual], pm=tuple(perceptual)), ""]
    out += ["Their cost:", "",
            markdown_table(t, ["name", "field", "params", "steps", "train_seconds", "ms_per_step", "samples_per_ray"],
                           {"train_seconds": 0, "ms_per_step": 0, "samples_per_ray": 1}), ""]
    out += stopped_lines(runs)
    out += render_claim(CLAIMS["dynamic"], runs, moving_floor_db)
    if "psnr_moving" in t:          # the procedural scene (real frames carry no motion masks)
        out += ["The report judged this on the real D-NeRF lego; the procedural scene's arm moves more than lego's "
                "shovel, which is where a deformation field should help.", ""]
    if not runs.empty:
        out += _dnerf_variant_lines(t, runs, moving_floor_db)
    out += ["![training curves](figures/pretrain/curves.png)", "", "![test frame](figures/pretrain/views.png)", "",
            "![speed vs accuracy](figures/pretrain/speed_accuracy.png)", "",
            "Time sweeps from a fixed camera: "
            + ", ".join(f"[{n}](figures/pretrain/{n}_time.gif)" for n in t["name"]), ""]
    return out


def _dnerf_variant_lines(table: pd.DataFrame, runs: pd.DataFrame, moving_floor_db: float | None) -> list[str]:
    """Every other dynamic member (a D-NeRF with other knobs, the space-time planes fields) against the report's
    ``dnerf`` and T-NeRF, paired by seed."""
    trained = set(runs["name"])
    variants = [(n, f) for n, f in zip(table["name"], table["field"])
                if n not in ("dnerf", "tnerf") and n in trained and f in FIELDS]
    out = []
    for name, field in variants:
        what = "a D-NeRF with other knobs" if field == "dnerf" else f"`{field}`: {FIELDS[field].summary}"
        out.append(f"`{name}` ({what}; `pretrain.models.{name}`) against the report's D-NeRF (`dnerf`) and T-NeRF, "
                   f"the same seeds:")
        out.append("")
        for other, verb in (("dnerf", "beats the report's D-NeRF"), ("tnerf", "beats T-NeRF")):
            for metric, label in (("psnr", "PSNR"), ("ssim", "SSIM"), ("psnr_moving", "moving-pixel PSNR")):
                if metric in runs and other in trained:
                    out.append(check_line(Check(f"`{name}` {verb} in {label}", "pretrain", name, other, metric),
                                          runs, moving_floor_db))
        out.append("")
    return out


def _ft_runs(inp: Inputs) -> pd.DataFrame:
    """One row per fine-tuning run at its last evaluation."""
    rows = []
    for path in overview.finetune_runs(inp.metrics):
        m = read_json(path)
        m["name"] = f"{m['model']}-{m['sampler']}"
        rows.append(m)
    return pd.DataFrame(rows)


def group_runs(inp: Inputs, group: str) -> pd.DataFrame:
    """The per-run metrics of a group (fine-tuning: each run at its last evaluation, named ``<model>-<sampler>``)."""
    return _ft_runs(inp) if group == "finetune" else inp.runs(group)


def finetune_section(inp: Inputs, moving_floor_db: float | None = None) -> list[str]:
    t = inp.table("finetune")
    if t is None:
        return ["_Fine-tuning table not found._", ""]
    runs = _ft_runs(inp)
    perceptual = [c for m in perceptual_names() for c in (m, f"{m}_moving") if c in t]
    starts = sorted({int(s) for s in runs["start_seed"]}) if "start_seed" in runs and not runs.empty else [0]
    named = ", ".join(map(str, starts))
    out = [f"Every run continues a pretrained model (weights, optimiser state, occupancy grid and step) of seed "
           f"{named}, as the report fine-tuned one pretrained model per sampler, guided by that model's own weight "
           "maps, with the same rays per step, learning-rate schedule and evaluation frames; only the pixel sampler "
           "differs, and the run's own seed (its pixel draws and point jitter). The seeds vary the fine-tuning, the "
           "pretrained starts the pretraining; a difference is called only where every start agrees in sign "
           "(verdict rule). `seeds` counts the runs (starts x seeds); `*_vs_uniform` is the paired difference to the "
           "uniform run of the same model, start and seed.", "",
           markdown_table(t, ["model", "sampler", "step", "seeds", "psnr", "ssim", "psnr_moving", "ssim_moving",
                              "psnr_vs_uniform", "psnr_moving_vs_uniform"],
                          pm=("psnr", "ssim", "psnr_moving", "ssim_moving", "psnr_vs_uniform",
                              "psnr_moving_vs_uniform")), "",
           "Perceptual and detail scores, and SSIM against uniform:", "",
           markdown_table(t, ["model", "sampler", "step", *perceptual, "ssim_vs_uniform"],
                          pm=(*perceptual, "ssim_vs_uniform")), "",
           "Their cost at the last evaluation step (`starts`: pretrained runs continued):", "",
           markdown_table(t[t["step"] == t["step"].max()], ["model", "sampler", "starts", "seeds", "train_seconds",
                                                             "sampler_seconds", "map_seconds", "fallbacks"],
                          {"train_seconds": 0, "sampler_seconds": 1, "map_seconds": 1}), ""]
    parts = inp.runs("finetune").get("moving_part")
    if parts is not None and parts.notna().any() and set(parts.dropna()) != {"motion masks"}:
        out += [f"These frames carry no motion masks: the `*_moving` metrics score {parts.dropna().iloc[0]}.", ""]
    uni = t[t["sampler"] == "uniform"]
    for model, grp in uni.groupby("model"):
        first, last = grp.sort_values("step").iloc[0], grp.sort_values("step").iloc[-1]
        out.append(f"- uniform {model} from step {int(first['step'])} to {int(last['step'])}: "
                   f"{first['psnr']:.2f} -> {last['psnr']:.2f} dB ({last['psnr'] - first['psnr']:+.2f} dB): the "
                   f"comparison is {'not ' if last['psnr'] > first['psnr'] else ''}made on a plateau.")
    out.append("")
    variants = mask_table(inp)
    if not variants.empty:
        chosen = variants.loc[variants["sampler's"], "variant"].iloc[0] if variants["sampler's"].any() else "n/a"
        scored = "iou" in variants and variants["iou"].notna().any()
        best = variants.loc[variants["iou"].idxmax(), "variant"] if scored else None
        rank = ("the best by IoU" if best == chosen else
                f"`{best}` has the best IoU" if best is not None else "no ground-truth motion to rank them")
        against = ("against the ground-truth moving pixels of the training frames" if scored else
                   "on real frames, which carry no motion masks: what each covers and costs")
        out += [f"The moving-region masks {against}, mean over the seeds of the weight maps (the delta sampler draws "
                f"from `{chosen}`: {rank}; the report's own recipe is `report`):", "",
                markdown_table(variants, ["variant", "recipe", "seeds", "iou", "precision", "recall", "mask_fraction",
                                          "seconds"],
                               {"iou": 3, "precision": 3, "recall": 3, "mask_fraction": 4, "seconds": 1},
                               pm=("iou",)), ""]
    for key in ("mse_psnr", "mse_detail", "delta_psnr", "delta_sharper"):
        if key == "delta_psnr":
            out += mask_lines(inp)
        out += render_claim(CLAIMS[key], runs, moving_floor_db)
    out += ["![curves](figures/finetune/curves.png)", ""]
    for start in starts:
        out += [f"![MSE weight map, pretrained seed {start}](figures/weightmaps/mse-{start}.png)", "",
                f"![delta map, pretrained seed {start}](figures/weightmaps/delta-{start}.png)", ""]
    for model in dict.fromkeys(t["model"]):
        out += [f"![{model} frames](figures/finetune/{model}_frames.png)", "",
                f"![{model} crops](figures/finetune/{model}_crops.png)", ""]
    return out


def mask_table(inp: Inputs) -> pd.DataFrame:
    """One row per scored mask variant: IoU (mean ± std over seeds), precision, recall, mask fraction, seconds."""
    from nerfpipe.config.finetune import MASK_VARIANTS
    records = inp.runs("weightmaps")
    if records.empty or "variants" not in records:
        return pd.DataFrame()
    rows = [{"variant": name, "seed": r["seed"], "sampler's": name == r.get("mask"), **scores}
            for r in records.to_dict("records") if isinstance(r.get("variants"), dict)
            for name, scores in r["variants"].items()]
    table = pd.DataFrame(rows)
    out = []
    for name, grp in table.groupby("variant", sort=False):
        recipe = MASK_VARIANTS[name].summary.replace("|", "\\|") if name in MASK_VARIANTS else ""   # in a table cell
        row = {"variant": name, "recipe": recipe,
               "seeds": len(grp), "sampler's": bool(grp["sampler's"].any())}
        for k in ("iou", "precision", "recall", "mask_fraction", "seconds"):
            if k in grp:
                row[k] = float(grp[k].mean())
        row["iou_std"] = float(grp["iou"].std(ddof=1)) if "iou" in grp and len(grp) > 1 else math.nan
        out.append(row)
    return pd.DataFrame(out)


def mask_lines(inp: Inputs) -> list[str]:
    """The delta sampler's mask beside its verdicts: how well it finds the moving part, how much it covers."""
    records = inp.runs("weightmaps")
    if records.empty or "mask_fraction" not in records:
        return []
    iou = records["iou"].dropna() if "iou" in records else pd.Series(dtype=float)
    found = (f"IoU {iou.mean():.2f} against the true moving pixels (seeds: "
             + ", ".join(f"{v:.2f}" for v in iou) + "), " if not iou.empty else "no ground-truth motion, ")
    return [f"The delta sampler's mask (`{records['mask'].iloc[0] if 'mask' in records else 'n/a'}`), beside its "
            f"verdicts: {found}covering {100 * records['mask_fraction'].mean():.1f} % of the training pixels; the "
            f"inside half of every batch draws from those.", ""]


MEMORY_BUDGET_MB = 2048


def memory_table(metrics_dir: Path) -> pd.DataFrame:
    """Per metrics group, the largest peak resident memory any of its runs recorded (``*peak_rss_mb`` keys: the
    stage's process while it trained or scored that run, its data included) and which run and phase it was."""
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
    return ["Peak resident memory of each run's training and evaluation (its metrics' `*peak_rss_mb`: the stage's "
            "process while it trained or scored that run, its data included), the largest run per group: the "
            f"largest, {worst['peak_rss_mb']:.0f} MB ({worst['group']} {worst['run']}), is {verdict} "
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
    return ["Every trained run: mean training seconds (log axis) against mean test PSNR, one marker per experiment, "
            "with each experiment's Pareto front. The 2D fit scores the fitted image, the NeRFs their held-out "
            "views; compare within an experiment.", "", "![speed vs accuracy](figures/overview/speed_accuracy.png)",
            "", "Seconds of training until the logged PSNR (held-out views; the fitted image for the 2D fit) first "
            "reached each level, mean over the seeds that reached it:", "",
            markdown_table(table, list(table.columns)), "", *memory_lines(inp)]


def stability_section(inp: Inputs) -> list[str]:
    out = []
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
    out = [f"Every candidate size trained {int(t['steps'].iloc[0])} steps from the same seed (`capacity` stages) and "
           f"was scored on the validation views, as many as its group's evaluation scores test views, spread over the "
           "split (model selection never sees the test views). The choice is the candidate with the fewest "
           "parameters whose PSNR is "
           f"within the tolerance of the best; a training member `{{model: auto}}` trains it.", "",
           markdown_table(t, ["group", "candidate", "chosen", "params", "psnr", "ssim", "train_seconds",
                              "ms_per_step", "samples_per_ray", "render_seconds_per_view"],
                          {"train_seconds": 1, "ms_per_step": 1, "samples_per_ray": 1,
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
    """Tables of the experiment sweeps run with ``make sweep`` (:mod:`nerfpipe.pipeline.sweeps`), where any exist."""
    tables = sorted(inp.tables.glob("sweep_*.csv"))
    if not tables:
        return []
    out = ["Each row is one `dvc exp` experiment of a sweep of `sweeps.yaml` (`make sweep NAME=...`); scores are the "
           "fine-tuning runs' metrics at their last evaluation step, mean over seeds.", ""]
    for path in tables:
        t = pd.read_csv(path)
        out += [f"### {path.stem.removeprefix('sweep_')}", "",
                markdown_table(t, list(t.columns), {c: METRICS["ssim"].digits for c in t.columns
                                                    if c.endswith(".ssim")}), ""]
    return out




@dataclass(frozen=True)
class Section:
    """One section of the report: its title (numbered in order by :func:`nerfpipe.reporting.report.build_report`)
    and the function that writes its lines (empty: the section is left out)."""
    title: str
    lines: Callable[[Inputs, ReportConfig], list[str]]


SECTIONS = (
    Section("2D fit: positional-encoding ablation (report Table 1)",
            lambda inp, cfg: ablation_section(inp, cfg.dpi, cfg.figure_width)),
    Section("Static NeRF (report Sec. 3)", lambda inp, cfg: static_section(inp)),
    Section("Dynamic NeRF pretraining: T-NeRF and D-NeRF (report Sec. 4)",
            lambda inp, cfg: dynamic_section(inp, cfg.moving_floor_db)),
    Section("Guided ray sampling: MSE-patch and delta-guided fine-tuning (report Secs. 5-6)",
            lambda inp, cfg: finetune_section(inp, cfg.moving_floor_db)),
    Section("Speed against accuracy, across the pipeline",
            lambda inp, cfg: speed_section(inp, cfg.psnr_levels, cfg.dpi, cfg.figure_width)),
    Section("Stability: where methods fail", lambda inp, cfg: stability_section(inp)),
    Section("Right-sizing: no bigger a model than a scene needs", lambda inp, cfg: capacity_section(inp)),
    Section("Sweeps (DVC experiments)", lambda inp, cfg: sweep_section(inp)),
)

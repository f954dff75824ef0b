"""The parts of the report around its sections: the scale table (the seed's setting against this run's), the
networks this run trained, the metrics defined once, and the conclusion that answers the seed's own. Every number
of this run is read from its tables and metrics files."""
from __future__ import annotations

import math

import pandas as pd

from nerfpipe.evaluation.claims import CLAIMS, judge
from nerfpipe.nerf.fields import FIELDS
from nerfpipe.reporting.inputs import Inputs
from nerfpipe.reporting.markdown import markdown_table

# The seed's own setting (its Secs. 3-6), quoted where it states it.
SEED_SCALE = {
    "static scene": "NeRF synthetic lego (resolution not stated)",
    "dynamic scene": "D-NeRF lego",
    "static NeRF": "140,000 iterations of the 5D NeRF (8×256, 64 + 128 samples), one run per variant",
    "dynamic pretraining": "\"to 50k\" iterations (Sec. 4 trains 40,000), one run per model",
    "fine-tuning": "evaluated at 100k / 140k / 190k (the delta run to 200k, its last 150k guided), one run each",
    "hardware and time": "one RTX 3090: about 5 hours for the static run, about 19 hours per 40k-step dynamic run",
}

METRICS_TEXT = (
    "**Metrics.** `psnr`: 10 log10(1 / MSE) on [0, 1] images (the seed's Table 1 used a peak of 255 on [0, 1] data, "
    "48.13 dB higher: `psnr_report`). `ssim`: SSIM with an 11×11 Gaussian window (σ 1.5). `msssim`: MS-SSIM over 3 "
    "scales. `vif`: pixel-domain visual information fidelity. `detail` (detail ratio): the render's high-frequency "
    "(Laplacian) energy over the truth's, 1 for the truth's detail, below 1 blurrier. `*_moving` / `*_static`: the "
    "same on the moving / static pixels (window metrics on a crop around the moving part); on real frames, which "
    "carry no motion masks, the square that `eval_finetune.region` names stands in for the moving part. "
    "`train_seconds`: wall-clock seconds of a training loop.")


def _steps(table: pd.DataFrame | None) -> str:
    if table is None or "steps" not in table:
        return "not run"
    steps = sorted({int(s) for s in table["steps"].dropna()})
    return " / ".join(f"{s:,}" for s in steps) + " steps"


def _seeds(table: pd.DataFrame | None) -> str:
    if table is None or "seeds" not in table:
        return ""
    counts = sorted({int(s) for s in table["seeds"].dropna()})
    return ", " + " or ".join(map(str, counts)) + (" seeds" if counts != [1] else " seed") + " per member"


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{seconds / 60:.1f} min"


def scale_table(inp: Inputs, data: dict[str, str], device: str) -> list[str]:
    """The seed's setting against this run's: data, steps, seeds, hardware and training time."""
    static, pretrain, finetune = inp.table("static"), inp.table("pretrain"), inp.table("finetune")
    ft = "not run"
    if finetune is not None and "step" in finetune:
        steps = sorted({int(s) for s in finetune["step"]})
        runs = int(finetune.groupby(["model", "sampler"])["seeds"].max().min())
        ft = f"evaluated at {' / '.join(f'{s:,}' for s in steps)} steps, {runs} runs per sampler and model"
    runs = [inp.runs(g) for g in ("ablate2d", "static", "pretrain", "finetune")]
    seconds = sum(float(r["train_seconds"].sum()) for r in runs if "train_seconds" in r)
    ours = {"static scene": data.get("static scene", "not run"), "dynamic scene": data.get("dynamic scene", "not run"),
            "static NeRF": _steps(static) + _seeds(static), "dynamic pretraining": _steps(pretrain) + _seeds(pretrain),
            "fine-tuning": ft, "hardware and time": f"{device}: {_hours(seconds)} of training loops in all"}
    rows = pd.DataFrame([{"": k, "the seed": v, "this run": ours[k]} for k, v in SEED_SCALE.items()])
    return ["## Scale: the seed's setting and this run's", "",
            markdown_table(rows, ["", "the seed", "this run"], {}), ""]


def networks_table(inp: Inputs) -> list[str]:
    """Each trained member: its field kind, what that is, parameters, point sampling and samples per ray."""
    rows = []
    for group, table in (("static", inp.table("static")), ("dynamic", inp.table("pretrain"))):
        if table is None:
            continue
        for _, r in table.iterrows():
            kind = FIELDS.get(str(r.get("field")))
            rows.append({"member": r["name"], "group": group, "field": r.get("field"),
                         "what": kind.summary if kind else "", "params": r.get("params"),
                         "point_sampler": r.get("point_sampler"), "samples_per_ray": r.get("samples_per_ray")})
    if not rows:
        return []
    out = ["## Networks", "",
           "Every member this run trained, with its parameter count and the samples per ray its point sampler kept "
           "(the occupancy grid skips empty space). Depth, width and encodings are the `params.yaml` keys "
           "(`nerf.field`, the group's `defaults`, the member's own keys)"]
    arch = _capacity_architecture(inp)
    out[-1] += (f"; {arch}." if arch else ".")
    return [*out, "", markdown_table(pd.DataFrame(rows), ["member", "group", "field", "what", "params",
                                                           "point_sampler", "samples_per_ray"],
                                     {"params": 0, "samples_per_ray": 1}), ""]


def _capacity_architecture(inp: Inputs) -> str:
    """The default member's architecture as the capacity stage recorded it (its `default` candidate)."""
    runs = inp.runs("capacity")
    if runs.empty or "field_config" not in runs:
        return ""
    parts = []
    for group in ("static", "dynamic"):
        rows = runs[(runs["group"] == group) & (runs["candidate"] == "default")]
        if rows.empty:
            continue
        f = rows.iloc[0]["field_config"]
        if not isinstance(f, dict) or f.get("depth") is None:
            continue
        enc = f"PE with {f['xyz_freqs']} / {f['dir_freqs']} frequencies for x / d" if f.get("xyz_freqs") else "no PE"
        time = f", PE(t) with {f['time_freqs']}" if f.get("time_freqs") else ""
        parts.append(f"the {group} `{f['field']}` here is {f['depth']}×{f['width']} ({f['sigma_activation']} density), "
                     f"{enc}{time}, {f['n_coarse']} samples per chord ({f['point_sampler']})")
    return "; ".join(parts)


def conclusion(inp: Inputs, moving_floor_db: float | None) -> list[str]:
    """Answers the seed's conclusion ("better training effects with less time consumption") with this run's
    numbers: the sampler verdicts, and the fastest static field against the seed's 5D NeRF."""
    out = ["## Conclusion", "",
           "The seed concludes that its two data-augmentation samplers reach \"better training effects with less time "
           "consumption\", with better perceptual quality from both and higher PSNR and SSIM from the delta sampler. "
           "On this run:", ""]
    from nerfpipe.reporting.sections import group_runs
    for key, what in (("mse_psnr", "MSE sampler, PSNR"), ("mse_detail", "MSE sampler, detail"),
                      ("delta_psnr", "delta sampler, whole frames"), ("delta_sharper", "delta sampler, moving part")):
        claim = CLAIMS[key]
        verdicts = [f"{c.label}: {judge(c, group_runs(inp, c.group), moving_floor_db).verdict}" for c in claim.checks]
        out.append(f"- {what}: " + "; ".join(verdicts) + ".")
    static = inp.table("static")
    if static is not None and {"psnr", "train_seconds", "name"} <= set(static.columns) and "nerf5d" in set(static["name"]):
        base = static[static["name"] == "nerf5d"].iloc[0]
        best = static.loc[static["psnr"].idxmax()]
        if best["name"] != "nerf5d" and not math.isnan(best["train_seconds"]):
            out.append(f"- Time: among the static fields `{best['name']}` reaches {best['psnr']:.2f} dB in "
                       f"{best['train_seconds']:.0f} s of training against the seed's 5D NeRF's {base['psnr']:.2f} dB "
                       f"in {base['train_seconds']:.0f} s (mean over seeds, the same steps).")
    out += ["", "A sampler's gain is a verdict only where its interval excludes zero on every pretrained start; the "
            "sections above give the sizes and the runs behind each.", ""]
    return out

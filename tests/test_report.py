"""The write-up: numbers come from the tables and per-run metrics, the report's own Table 1 stands beside ours in
both PSNR conventions, and every claim gets the verdict the rule gives for the per-seed numbers."""
import json

import imageio.v3 as iio
import pandas as pd

from nerfpipe.config.report import ReportConfig
from nerfpipe.evaluation.reference import TABLE1
from nerfpipe.image.metrics import REPORT_PSNR_OFFSET_DB
from nerfpipe.reporting.inputs import Inputs
from nerfpipe.reporting.markdown import ratio_phrase
from nerfpipe.reporting.report import build_report
from nerfpipe.reporting.sections import memory_lines, memory_table


def _inputs(tmp_path) -> Inputs:
    inp = Inputs(tables=tmp_path / "tables", metrics=tmp_path / "metrics", logs=tmp_path / "logs",
                 figures=tmp_path / "figures", capacity=tmp_path / "capacity")
    inp.tables.mkdir(parents=True)
    return inp


def _metric(inp, group, run, **values):
    path = inp.metrics / group / f"{run}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(values))


def _ablation(inp, psnrs: dict[str, tuple[float, float]]):
    rows = []
    for name, (a, b) in psnrs.items():
        row = TABLE1[name]
        for seed, p in enumerate((a, b)):
            _metric(inp, "ablate2d", f"{name}-{seed}", config=name, seed=seed, psnr=p, psnr_report=p + 48.13,
                    ssim=0.9, train_seconds=10.0, params=100, steps=10)
        rows.append(dict(name=name, layers=row.layers, width=row.width, freqs=row.freqs, pe=row.pe, seeds=2,
                         params=100, psnr=(a + b) / 2, psnr_std=abs(a - b) / 2 ** 0.5, psnr_report=(a + b) / 2 + 48.13,
                         ssim=0.9, ssim_std=0.0, train_seconds=10.0))
    pd.DataFrame(rows).to_csv(inp.tables / "ablation2d.csv", index=False)


def test_table1_of_the_report_stands_beside_ours_in_both_conventions(tmp_path):
    inp = _inputs(tmp_path)
    _ablation(inp, {"l3": (29.0, 29.2), "l4": (31.0, 31.2), "l5": (31.1, 31.0), "w64": (20.0, 20.1),
                    "w256": (25.0, 25.1), "f2": (24.0, 24.2), "f5": (30.0, 30.1), "nope": (18.0, 18.2)})
    text = build_report(inp, {})
    l5 = TABLE1["l5"]
    # the seed's standard PSNR (31.95), then ours minus theirs; its peak-255 value (80.08) in the last column
    assert f"| {l5.psnr_report - REPORT_PSNR_OFFSET_DB:.2f} | {31.05 - l5.psnr:.2f} |" in text
    assert f"| {l5.psnr_report:.2f} |" in text
    # verdicts against the spread: 3 < 4 holds clearly, 4 < 5 is within noise, so the chain is within noise
    assert "- more layers (3 < 4 < 5 at width 1024): **within noise**" in text
    assert "- more width (64 < 256 < 1024 at 4 layers): **holds**" in text
    assert "no PE is the worst row: **holds**" in text
    assert ("the size of the no-PE drop (l4 - nope): +13.00 dB, 95 % CI [+13.00, +13.00], 2 seeds, detectable 0.00 "
            "here, 7.35 dB in the report") in text
    assert "Spearman rank correlation" in text
    # the fidelity chart (ours against the report's rows) is drawn and linked
    assert "](figures/overview/table1_fidelity.png)" in text
    height, width = iio.imread(inp.figures / "overview" / "table1_fidelity.png").shape[:2]
    assert height > 200 and width > 200


def test_claims_of_the_samplers_get_paired_verdicts(tmp_path):
    inp = _inputs(tmp_path)
    pd.DataFrame([dict(model="dnerf", sampler="uniform", step=3, seeds=2, psnr=20.0)]).to_csv(
        inp.tables / "finetune.csv", index=False)
    for seed, (uni, mse, tu, td) in enumerate([(20.0, 19.5, 21.0, 21.3), (20.2, 19.6, 21.1, 21.35),
                                               (20.1, 19.55, 21.05, 21.33)]):
        for model, sampler, p in (("dnerf", "uniform", uni), ("dnerf", "mse", mse), ("tnerf", "uniform", tu),
                                  ("tnerf", "delta", td)):
            _metric(inp, "finetune", f"{model}-{sampler}-{seed}", model=model, sampler=sampler, seed=seed, psnr=p,
                    ssim=0.8 + (0.01 if sampler == "delta" else 0) + 0.001 * seed, psnr_moving=10.0,
                    train_seconds=5.0, sampler_fallback=None)
    text = build_report(inp, {}, ReportConfig(moving_floor_db=5.0))
    assert "- the MSE sampler's PSNR is lower than uniform's: **holds** (-0.55 dB" in text
    assert "- the delta sampler gives higher PSNR (the report: +0.2 dB): **holds** (+0.28 dB" in text
    assert "- the delta sampler gives higher SSIM: **holds**" in text
    assert "- the delta sampler gives higher PSNR on the moving pixels: **within noise** (+0.00 dB" in text
    # where the uniform baseline does not reconstruct the moving part (10 dB < a 15 dB floor), no verdict on it
    strict = build_report(inp, {}, ReportConfig(moving_floor_db=15.0))
    assert ("- the delta sampler gives higher PSNR on the moving pixels: **not testable here** (`tnerf-uniform` "
            "reconstructs no moving part here: moving-pixel PSNR 10.00 dB < 15 dB; the difference would be +0.00 dB"
            in strict)
    assert "- the delta sampler gives higher PSNR (the report: +0.2 dB): **holds**" in strict    # whole frames: judged


def test_fine_tuning_runs_pair_by_pretrained_start_and_seed(tmp_path):
    """Two pretrained starts 5 dB apart: each MSE run is compared with the uniform run of its own start and seed
    (pairing by seed alone would mix the starts); a gain only one start shows is within noise."""
    inp = _inputs(tmp_path)
    pd.DataFrame([dict(model="dnerf", sampler="uniform", step=3, seeds=6, psnr=20.0)]).to_csv(
        inp.tables / "finetune.csv", index=False)
    for start, base in ((0, 20.0), (1, 25.0)):
        for seed in range(3):
            jitter = 0.01 * seed
            runs = (("dnerf", "uniform", base + jitter), ("dnerf", "mse", base - 0.5 + jitter),
                    ("tnerf", "uniform", base), ("tnerf", "delta", base + (0.5 if start == 0 else -0.02) + jitter))
            for model, sampler, p in runs:
                _metric(inp, "finetune", f"{model}-{sampler}-from{start}-{seed}", model=model, sampler=sampler,
                        start_seed=start, seed=seed, psnr=p, ssim=0.8, psnr_moving=20.0, train_seconds=5.0,
                        sampler_fallback=None)
    text = build_report(inp, {}, ReportConfig(moving_floor_db=5.0))
    assert ("- the MSE sampler's PSNR is lower than uniform's: **holds** (-0.50 dB, 95 % CI [-0.50, -0.50], 6 runs "
            "from 2 pretrained starts (by start -0.50 / -0.50)") in text
    # +0.5 dB from start 0, -0.02 from start 1: within noise, each start's own mean beside the pooled one
    assert "- the delta sampler gives higher PSNR (the report: +0.2 dB): **within noise** (+0.25 dB, 95 % CI" in text
    assert "6 runs from 2 pretrained starts (by start +0.51 / -0.01)" in text


def test_other_dynamic_members_are_paired_with_the_reports_dnerf_and_tnerf(tmp_path):
    inp = _inputs(tmp_path)
    psnrs = {"tnerf": (18.8, 18.7, 18.75), "dnerf": (17.4, 17.6, 17.5), "dnerf_t4": (19.1, 18.7, 18.9),
             "kp": (18.0, 18.1, 18.2)}
    rows = []
    for name, values in psnrs.items():
        field = {"tnerf": "tnerf", "kp": "kplanes"}.get(name, "dnerf")
        for seed, p in enumerate(values):
            _metric(inp, "pretrain", f"{name}-{seed}", name=name, field=field, seed=seed, psnr=p, ssim=0.7,
                    psnr_moving=7.0 + seed, psnr_min_view=p - 1, train_seconds=40.0)
        rows.append(dict(name=name, field=field, seeds=len(values), psnr=sum(values) / len(values), ssim=0.7))
    pd.DataFrame(rows).to_csv(inp.tables / "pretrain.csv", index=False)
    text = build_report(inp, {})
    assert "`dnerf_t4` (a D-NeRF with other knobs; `pretrain.models.dnerf_t4`)" in text
    assert "`kp` (`kplanes`: K-Planes-style space" in text            # a beyond-report field: named by its kind
    assert "- `kp` beats T-NeRF in PSNR: **does not hold** (-0.65 dB" in text
    # +1.7, +1.1, +1.4 dB over dnerf: holds; +0.3, 0.0, +0.15 over tnerf, the spread as large as the mean: within noise
    assert "- `dnerf_t4` beats the report's D-NeRF in PSNR: **holds** (+1.40 dB" in text
    assert "- `dnerf_t4` beats T-NeRF in PSNR: **within noise** (+0.15 dB" in text
    assert "- `dnerf_t4` beats T-NeRF in SSIM: **within noise** (+0.0000" in text
    assert "`tnerf` (" not in text and "`dnerf` (a D-NeRF" not in text


def test_missing_inputs_are_said_not_invented(tmp_path):
    text = build_report(_inputs(tmp_path), {})
    for what in ("2D ablation table", "Static NeRF table", "Dynamic pretrain table", "Fine-tuning table"):
        assert f"_{what} not found._" in text


def test_speed_ratios_say_slower_when_they_are(tmp_path):
    assert ratio_phrase(250, 100) == "2.5x faster"
    assert ratio_phrase(80, 100) == "1.2x slower"          # never "0.8x faster"
    inp = _inputs(tmp_path)
    common = dict(ssim=0.8, params=10, steps=10, seeds=1, field="nerf5d")
    pd.DataFrame([dict(name="nerf5d", point_sampler="occupancy", psnr=21.5, train_seconds=300, samples_per_ray=12.0,
                       render_seconds_per_view=0.2, **common),
                  dict(name="nerf5d_hier", point_sampler="hierarchical", psnr=21.8, train_seconds=240,
                       samples_per_ray=96.0, render_seconds_per_view=1.6, **common)]).to_csv(
        inp.tables / "static.csv", index=False)
    assert "300 vs 240 s of training (1.2x slower)" in build_report(inp, {})


def test_time_to_psnr_reads_only_the_logs_of_current_runs(tmp_path):
    # a member removed from params.yaml leaves its DVCLive logs behind; the table must not list it
    from nerfpipe.training.logs import PLOTS
    inp = _inputs(tmp_path)
    for run, psnrs in (("nerf5d-0", (12.0, 16.0)), ("gone-0", (15.5, 19.0))):
        series = inp.logs / "train_static" / run / PLOTS / "val"
        series.mkdir(parents=True)
        for key, values in (("psnr", psnrs), ("train_seconds", (10.0, 20.0))):
            rows = "".join(f"{(i + 1) * 10}\t{v}\n" for i, v in enumerate(values))
            (series / f"{key}.tsv").write_text(f"step\t{key}\n{rows}")
    _metric(inp, "static", "nerf5d-0", name="nerf5d", seed=0, train_seconds=20.0, psnr=16.0, psnr_min_view=15.0,
            worst_view=0, ssim=0.5, grid_fallbacks=0, final_val_opacity=0.3, field="nerf5d", point_sampler="occupancy")
    text = build_report(inp, {}, ReportConfig(psnr_levels=(15.0,)))
    assert "| static: nerf5d | 20 s |" in text
    assert "static: gone" not in text


def test_memory_table_finds_each_groups_largest_peak_and_the_report_flags_the_budget(tmp_path):
    runs = {"static/nerf5d-0": {"train_peak_rss_mb": 900.0, "eval_peak_rss_mb": 950.0},
            "static/nerf5d-1": {"train_peak_rss_mb": 2300.0, "eval_peak_rss_mb": float("nan")},
            "finetune/tnerf-delta-from0-0": {"peak_rss_mb": 700.0, "psnr": 20.0},
            "weightmaps/delta-0": {"iou": 0.5}}
    for name, values in runs.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f"{name}.json").write_text(json.dumps(values))
    table = memory_table(tmp_path).set_index("group")
    assert list(table.index) == ["finetune", "static"]            # weightmaps records no memory
    assert table.loc["static", "peak_rss_mb"] == 2300.0 and table.loc["static", "run"] == "nerf5d-1"
    assert table.loc["static", "phase"] == "train" and table.loc["finetune", "phase"] == "run"
    assert table.loc["static", "runs"] == 2
    text = "\n".join(memory_lines(Inputs(tmp_path, tmp_path, tmp_path, tmp_path, tmp_path)))
    assert "2300 MB (static nerf5d-1), is over the 2048 MB budget" in text


def test_the_header_names_the_cpu_model_and_the_precisions_the_runs_recorded(tmp_path):
    from nerfpipe.reporting.report import cpu_model, run_precisions
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 7B13\nflags\t: avx2\n")
    assert cpu_model(cpuinfo) == "AMD EPYC 7B13"
    inp = _inputs(tmp_path)
    _metric(inp, "group_a", "a-0", precision="bf16")         # groups no section reads: the header scans them all
    _metric(inp, "group_a", "a-1", precision="bf16")
    _metric(inp, "group_b", "b-0", precision="fp32")
    _metric(inp, "group_b", "delta-0", iou=0.2)              # records no training precision
    assert run_precisions(inp.metrics) == {"bf16": 2, "fp32": 1}
    assert "they trained with: bf16 (2 runs), fp32 (1 runs)" in build_report(inp, {})


def test_the_report_opens_with_every_claims_verdict_in_one_table(tmp_path):
    """The summary table gives each comparison the verdict its section gives, and says why one has none."""
    inp = _inputs(tmp_path)
    pd.DataFrame([dict(model="dnerf", sampler="uniform", step=3, seeds=3, psnr=20.0)]).to_csv(
        inp.tables / "finetune.csv", index=False)
    for seed in range(3):
        for sampler, p in (("uniform", 20.0), ("mse", 19.5 + 0.01 * seed)):
            _metric(inp, "finetune", f"dnerf-{sampler}-from0-{seed}", model="dnerf", sampler=sampler, start_seed=0,
                    seed=seed, psnr=p, ssim=0.8, detail=0.5, train_seconds=5.0, sampler_fallback=None)
    text = build_report(inp, {})
    summary = text[text.index("## Summary"):text.index("## 1.")]
    assert ("| Sec. 5 | the MSE sampler's PSNR is lower than uniform's | none (qualitative) | holds | -0.49 dB "
            "[-0.51, -0.47], 3 seeds |") in summary
    assert "- the MSE sampler's PSNR is lower than uniform's: **holds** (-0.49 dB" in text
    # the runs exist but their metrics file has no msssim: not scored, rather than "no such run"
    assert ("| the MSE sampler gives higher MS-SSIM | none (qualitative) | not run | `msssim` is not scored in "
            "metrics/finetune") in summary
    assert ("| the delta sampler gives higher PSNR (the report: +0.2 dB) | +0.2 dB (Fig. 17) | not run | this run has "
            "no `tnerf-delta`") in summary
    # Table 1's differences are the seed's own figures
    assert "| more layers (3 < 4 < 5 at width 1024) | +1.15, +0.38 dB (Table 1) |" in summary


def test_a_moving_part_claim_on_frames_without_motion_masks_says_so():
    from nerfpipe.reporting.claims import claims_table
    pretrain = pd.DataFrame([dict(name=name, seed=seed, psnr=p + 0.1 * seed, ssim=0.9)
                             for seed in range(2) for name, p in (("tnerf", 24.0), ("dnerf", 23.0))])
    table = "\n".join(claims_table(lambda group: pretrain if group == "pretrain" else pd.DataFrame()))
    assert ("| on the moving pixels (PSNR) | none (qualitative) | not run | `psnr_moving` needs motion masks, which "
            "real frames lack") in table
    assert "| T-NeRF beats D-NeRF in PSNR | none (qualitative) | holds | +1.00 dB" in table

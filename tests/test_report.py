"""The write-up reads its numbers from the tables and checks the report's claims against them."""
import pandas as pd

from nerfpipe.report import build_report, ratio_phrase


def _write(tables, name, rows):
    pd.DataFrame(rows).to_csv(tables / name, index=False)


def test_report_states_which_findings_hold(tmp_path):
    rows = [dict(name=n, layers=4, width=1024, freqs=10, pe=n != "nope", params=1000, psnr=p, psnr_report=p + 48.13,
                 ssim=0.9, train_seconds=s)
            for n, p, s in [("l3", 28.0, 20), ("l4", 30.0, 30), ("l5", 29.5, 40), ("w64", 18.0, 2), ("w256", 24.0, 5),
                            ("f2", 22.0, 30), ("f5", 27.0, 30), ("nope", 17.0, 30)]]
    _write(tmp_path, "ablation2d.csv", rows)
    _write(tmp_path, "static.csv", [dict(name="nerf5d", field="nerf5d", psnr=20.0, ssim=0.8, params=10),
                                    dict(name="nerf3d", field="nerf3d", psnr=19.5, ssim=0.8, params=9),
                                    dict(name="nerf5d_nope", field="nerf5d_nope", psnr=15.0, ssim=0.6, params=9)])
    _write(tmp_path, "pretrain.csv", [dict(name="tnerf", field="tnerf", psnr=21.0, ssim=0.8, psnr_moving=15.0,
                                           psnr_static=22.0, params=10),
                                      dict(name="dnerf", field="dnerf", psnr=20.0, ssim=0.8, psnr_moving=16.0,
                                           psnr_static=21.0, params=12)])
    text = build_report(tmp_path, {"static scene": "procedural"})
    assert "More layers is better (3 < 4 < 5 at width 1024): l3 28.00 < l4 30.00 < l5 29.50 dB — does NOT hold." in text
    assert "More width is better (64 < 256 < 1024 at 4 layers): w64 18.00 < w256 24.00 < l4 30.00 dB — holds." in text
    assert "no-PE has 17.00 dB — holds." in text
    assert "5D with PE vs without PE: +5.00 dB; 5D vs 3D (directions): +0.50 dB — holds." in text
    assert "- moving pixels: T-NeRF 15.00 dB, D-NeRF 16.00 dB — D-NeRF wins (-1.00 dB)." in text
    assert "The report found T-NeRF better than D-NeRF on lego: holds here (+1.00 dB)." in text
    assert "5D vs 3D: directions help (+0.50 dB)." in text


def test_small_differences_are_ties(tmp_path):
    _write(tmp_path, "pretrain.csv", [dict(name="tnerf", field="tnerf", psnr=17.00, ssim=0.5, params=1),
                                      dict(name="dnerf", field="dnerf", psnr=17.04, ssim=0.5, params=1)])
    text = build_report(tmp_path, {})
    assert "- whole frames: T-NeRF 17.00 dB, D-NeRF 17.04 dB — no measurable difference" in text
    assert "tie at this budget here (-0.04 dB)" in text


def test_missing_tables_are_said_not_invented(tmp_path):
    text = build_report(tmp_path, {})
    assert "_2D ablation table not found._" in text and "_Static NeRF table not found._" in text


def test_sampler_comparison_pairs_variants_of_the_same_field(tmp_path):
    common = dict(ssim=0.8, params=10, steps=1000)
    _write(tmp_path, "static.csv", [
        dict(name="nerf5d", field="nerf5d", point_sampler="occupancy", psnr=21.5, train_seconds=100,
             samples_per_ray=12.0, render_seconds_per_view=0.2, **common),
        dict(name="nerf3d", field="nerf3d", point_sampler="occupancy", psnr=21.0, train_seconds=90,
             samples_per_ray=13.0, render_seconds_per_view=0.2, **common),
        dict(name="nerf5d_hier", field="nerf5d", point_sampler="hierarchical", psnr=21.8, train_seconds=250,
             samples_per_ray=96.0, render_seconds_per_view=1.6, **common)])
    text = build_report(tmp_path, {})
    assert ("- `nerf5d` (occupancy) vs `nerf5d_hier` (hierarchical), same field and steps: 21.50 vs 21.80 dB "
            "(-0.30 dB), 100 vs 250 s of training (2.5x faster), 12.0 vs 96 network queries per ray, "
            "0.20 vs 1.60 s per rendered view.") in text
    assert "`nerf3d` (occupancy) vs" not in text
    assert "All variants trained 1000 steps (90-250 s each)" in text


def test_speed_ratios_say_slower_when_they_are(tmp_path):
    assert ratio_phrase(250, 100) == "2.5x faster"
    assert ratio_phrase(80, 100) == "1.2x slower"          # never "0.8x faster"
    pair = [dict(name="nerf5d", field="nerf5d", point_sampler="occupancy", psnr=21.5, train_seconds=300,
                 samples_per_ray=12.0, render_seconds_per_view=0.2, ssim=0.8, params=10, steps=10),
            dict(name="nerf5d_hier", field="nerf5d", point_sampler="hierarchical", psnr=21.8, train_seconds=240,
                 samples_per_ray=96.0, render_seconds_per_view=1.6, ssim=0.8, params=10, steps=10)]
    _write(tmp_path, "static.csv", pair)
    assert "300 vs 240 s of training (1.2x slower)" in build_report(tmp_path, {})

"""Figures a reader can use: labels placed where no two texts overlap, shared y-scales where fine-tuning panels
are compared, the pretrained start on the fine-tuning curves. Each figure is rendered from constructed tables
shaped like the pipeline's, crowded on purpose."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from nerfpipe.reporting import figures, fit2d, overview  # noqa: E402
from nerfpipe.reporting import finetune as finetune_figures  # noqa: E402
from nerfpipe.reporting.labels import LEADER_RING, data_boxes, overlapping_texts, place_labels, texts_on_data  # noqa: E402


@pytest.fixture
def saved(monkeypatch):
    """Keep each figure open instead of writing it, so the test can measure its texts."""
    kept = []
    for module in (figures, overview, fit2d, finetune_figures):
        if hasattr(module, "save"):
            monkeypatch.setattr(module, "save", lambda fig, out, **kw: kept.append(fig))
    yield kept
    plt.close("all")


def test_the_overlap_check_finds_two_labels_on_one_point():
    fig, ax = plt.subplots()
    ax.annotate("nerf5d", (1, 1))
    ax.annotate("nerf3d", (1, 1))
    assert ("nerf5d", "nerf3d") in overlapping_texts(fig)
    plt.close(fig)


def test_placed_labels_on_one_crowded_spot_never_overlap():
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    names = [f"dnerf-sampler-{i}" for i in range(7)]
    place_labels(ax, [(5.0, 5.0 + 0.01 * i) for i in range(7)], names)
    assert overlapping_texts(fig) == []
    assert sorted(t.get_text() for t in ax.texts) == sorted(names)
    # a label pushed far from its point gets a leader line to it, a near one none
    far = {t.get_text() for t in ax.texts if max(map(abs, t.xyann)) >= LEADER_RING}
    assert far and far == {t.get_text() for t in ax.texts if t.arrow_patch is not None}
    plt.close(fig)


def test_the_data_check_finds_a_label_on_a_marker_and_one_on_an_error_bar():
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.errorbar([1.0, 2.0], [1.0, 1.0], yerr=[0.0, 0.5], fmt="s", ms=5, capsize=2, lw=0, elinewidth=1)
    ax.set_xlim(0, 3)
    ax.set_ylim(0, 2)
    ax.annotate("on the marker", (1.0, 1.0), ha="center", va="center")
    ax.annotate("on the bar", (2.0, 1.3), ha="center", va="center")
    ax.annotate("clear", (1.5, 1.8), ha="center", va="center")
    assert sorted(texts_on_data(fig)) == ["on the bar", "on the marker"]
    # a box per marker (2), per cap (a lower and an upper one per point: 4) and per error bar (2)
    assert len(data_boxes(ax)) == 2 + 4 + 2
    plt.close(fig)


def test_placed_labels_keep_off_the_markers_and_error_bars_of_a_crowded_cluster(saved):
    # the default run's Table 1 cluster: four rows within 1 s and 6 dB of each other, with their error bars
    rows = [("l3", 7.1, 30.5, 0.9), ("l5", 6.8, 30.3, 0.3), ("l4", 6.5, 32.1, 0.6), ("f5", 6.2, 36.3, 0.6),
            ("f2", 6.1, 28.3, 0.05), ("nope", 5.6, 17.3, 0.1), ("w256", 0.8, 22.9, 0.1), ("w64", 0.63, 16.2, 0.3)]
    runs = pd.DataFrame([{"group": "2D fit (Table 1)", "method": m, "seed": seed, "train_seconds": secs,
                          "psnr": psnr + (std if seed else -std) / 2 ** 0.5, "run": f"{m}-{seed}"}
                         for m, secs, psnr, std in rows for seed in range(2)])
    overview.plot_speed_accuracy(runs, "unused.png", dpi=100, width=9.0)
    fig = saved[-1]
    assert overlapping_texts(fig) == [] and texts_on_data(fig) == []
    assert {t.get_text() for t in fig.axes[0].texts} == {r[0] for r in rows}


def _speed_runs() -> pd.DataFrame:
    rows = []
    for group, methods, secs, psnr in (("2D fit (Table 1)", ["l3", "l4", "l5", "w64", "w256", "f2", "f5", "nope"], 4, 30),
                                       ("static NeRF", ["nerf5d", "nerf3d", "nerf5d_nope", "planes"], 35, 23),
                                       ("dynamic pretrain", ["tnerf", "dnerf"], 90, 25),
                                       ("dynamic fine-tune", ["dnerf-uniform", "tnerf-uniform", "dnerf-mse",
                                                              "tnerf-delta"], 100, 25.2)):
        for i, m in enumerate(methods):
            for seed in range(2):
                rows.append({"group": group, "method": m, "seed": seed, "train_seconds": secs * (1 + 0.02 * i),
                             "psnr": psnr + 0.05 * i + 0.1 * seed, "run": f"{m}-{seed}"})
    return pd.DataFrame(rows)


def test_the_overview_speed_chart_labels_every_method_without_overlap(saved):
    means = overview.plot_speed_accuracy(_speed_runs(), "unused.png", dpi=80, width=9.0)
    fig = saved[-1]
    assert overlapping_texts(fig) == [] and texts_on_data(fig) == []
    assert {t.get_text() for t in fig.axes[0].texts} == set(means["method"])


def test_the_static_and_2d_speed_charts_label_without_overlap_and_start_at_no_negative_time(saved):
    static = pd.DataFrame({"name": ["nerf5d", "nerf3d", "nerf5d_nope", "planes"], "params": [49588, 48292, 42676, 269331],
                           "train_seconds": [35.1, 35.0, 36.0, 35.5], "psnr": [23.39, 23.35, 17.4, 25.55],
                           "psnr_std": [0.13, 0.15, 0.1, 0.2]})
    figures.plot_speed_accuracy(static, "unused.png", "static")
    ax = saved[-1].axes[0]        # times within a decade: a linear axis from 0 at the least
    assert overlapping_texts(saved[-1]) == [] and texts_on_data(saved[-1]) == []
    assert ax.get_xscale() == "linear" and ax.get_xlim()[0] >= 0
    rows = pd.DataFrame({"name": ["l3", "l4", "l5", "w64"], "layers": [3, 4, 5, 4], "width": [1024, 1024, 1024, 64],
                         "freqs": [10] * 4, "pe": [True] * 4, "params": [2146307, 3195907, 4245507, 15427],
                         "train_seconds": [3.1, 4.5, 5.3, 0.4], "psnr": [30.44, 32.09, 30.24, 16.17],
                         "psnr_std": [0.98, 0.6, 0.25, 0.33]})
    fit2d.plot_speed_accuracy(rows, "unused.png")
    ax = saved[-1].axes[0]        # 0.4 to 5.3 s: a log axis
    assert overlapping_texts(saved[-1]) == [] and texts_on_data(saved[-1]) == []
    assert ax.get_xscale() == "log" and ax.get_xlim()[0] > 0
    assert "fitted image" in ax.get_ylabel() and "test" not in ax.get_ylabel()


def test_the_table1_fidelity_chart_labels_without_overlap(saved):
    rows = pd.DataFrame({"name": ["l3", "l4", "l5", "w64", "w256", "f2", "f5", "nope"],
                         "seed_psnr": [30.42, 31.57, 31.95, 25.62, 28.65, 25.46, 28.39, 24.22],
                         "psnr": [30.44, 32.09, 30.24, 16.17, 22.88, 28.26, 36.25, 17.27],
                         "psnr_std": [0.98, 0.6, 0.25, 0.33, 0.15, 0.04, 0.65, 0.09]})
    overview.plot_table1_fidelity(rows, "unused.png", dpi=80, width=9.0)
    assert overlapping_texts(saved[-1]) == [] and texts_on_data(saved[-1]) == []


def test_fine_tuning_curves_share_each_rows_scale_and_start_at_the_pretrained_score(saved):
    rows = pd.DataFrame([{"model": m, "sampler": s, "start_seed": 0, "seed": seed, "step": step,
                          "psnr": base + 0.01 * step / 100 + 0.05 * seed, "ssim": 0.9}
                         for m, base, samplers in (("dnerf", 20.0, ("uniform", "mse")), ("tnerf", 25.0, ("uniform", "delta")))
                         for s in samplers for seed in range(3) for step in (5100, 5200, 5300)])
    start = pd.DataFrame([{"model": "dnerf", "start_seed": 0, "step": 5000, "psnr": 19.5, "ssim": 0.88},
                          {"model": "tnerf", "start_seed": 0, "step": 5000, "psnr": 24.5, "ssim": 0.89}])
    finetune_figures.plot_curves(rows, "unused.png", start=start)
    fig = saved[-1]
    psnr_dnerf, psnr_tnerf = fig.axes[0], fig.axes[1]
    assert psnr_dnerf.get_ylim() == psnr_tnerf.get_ylim()          # one PSNR scale for both models
    starts = [line for line in psnr_dnerf.get_lines() if line.get_label() == "pretrained start"]
    assert len(starts) == 1 and tuple(starts[0].get_xydata()[0]) == (5000.0, 19.5)
    for line in psnr_dnerf.get_lines():
        if line.get_label().startswith(("uniform", "mse")):
            assert tuple(line.get_xydata()[0]) == (5000.0, 19.5)    # every sampler's line leaves from the start
    assert overlapping_texts(fig) == []


def test_crop_panels_show_pixels_unsmoothed_with_the_crops_psnr(saved):
    rng = np.random.default_rng(0)
    gt = rng.random((40, 40, 3)).astype(np.float32)
    renders = {"uniform": {10: (gt * 255).astype(np.uint8)}, "delta": {10: (gt * 255).astype(np.uint8)}}
    finetune_figures.plot_frames(renders, gt, "unused.png", "crops", box=(0, 0, 8, 8),
                                 scores={("uniform", 10): 31.5, ("delta", 10): 32.25})
    fig = saved[-1]
    titles = [ax.get_title() for ax in fig.axes]
    assert "uniform, step 10\n31.50 dB" in titles and "delta, step 10\n32.25 dB" in titles
    assert all(im.get_interpolation() == "nearest" for ax in fig.axes for im in ax.get_images())
    # each panel framed (white crops on a white page), without ticks
    assert all(ax.axison and all(s.get_visible() for s in ax.spines.values()) and not ax.get_xticks().size
               for ax in fig.axes if ax.get_images())
    assert "8 x 8 px crops, enlarged with nearest-neighbour" in fig._suptitle.get_text()   # labelled as such
    assert overlapping_texts(fig) == []


def test_the_2d_reconstructions_keep_every_panel_title_off_the_images(saved, tmp_path):
    import imageio.v3 as iio
    rng = np.random.default_rng(0)
    image = tmp_path / "image.png"
    iio.imwrite(image, (rng.random((40, 40, 3)) * 255).astype(np.uint8))
    names = ["l3", "l4", "l5", "w64", "w256", "f2", "f5", "nope"]
    for name in names:
        (tmp_path / "runs" / f"{name}-0").mkdir(parents=True)
        iio.imwrite(tmp_path / "runs" / f"{name}-0" / "recon.png", (rng.random((40, 40, 3)) * 255).astype(np.uint8))
    table = pd.DataFrame({"name": names, "layers": [3, 4, 5, 4, 4, 4, 4, 4], "width": [1024] * 3 + [64, 256] + [1024] * 3,
                          "freqs": [10] * 5 + [2, 5, 10], "pe": [True] * 7 + [False], "psnr": np.linspace(16, 36, 8),
                          "psnr_report": np.linspace(64, 84, 8)})
    fit2d.plot_reconstructions(table, image, tmp_path / "runs", 0, "unused.png")
    assert overlapping_texts(saved[-1]) == []

"""The stability outcome rule (diverged / collapsed / stalled / trained) on constructed results, and the background
PSNR it compares against, computed by hand."""
import math

import numpy as np
import pytest

from nerfpipe.evaluation.stability import OUTCOMES, background_psnr, outcome

RULE = dict(collapse_opacity=0.01, stall_db=1.0)


@pytest.mark.parametrize("diverged_at, opacity, psnr, expected", [
    (37, 0.9, 30.0, "diverged"),          # a non-finite loss wins over any score
    (-1, math.nan, math.nan, "diverged"),  # diverged at an unknown step
    (None, 0.005, 25.0, "collapsed"),     # renders the background only, whatever its PSNR
    (None, math.nan, 25.0, "collapsed"),  # NaN opacity is not a trained field
    (None, 0.01, 12.9, "stalled"),        # at the collapse threshold: not collapsed, but < 12 + 1 dB
    (None, 0.5, math.nan, "stalled"),
    (None, 0.5, 13.0, "trained"),         # exactly background + stall_db
    (None, 0.5, 20.0, "trained"),
])
def test_each_outcome_at_and_around_its_threshold(diverged_at, opacity, psnr, expected):
    assert outcome(diverged_at, opacity, psnr, 12.0, **RULE) == expected
    assert expected in OUTCOMES


def test_background_psnr_is_the_psnr_of_an_empty_field():
    # two 2x2 frames; against white (1.0) the errors are (1 - v)^2
    frames = np.array([np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.9)])
    by_hand = np.mean([10 * math.log10(1 / 0.25), 10 * math.log10(1 / 0.01)])     # 6.0206 and 20 dB
    assert background_psnr(frames, white_background=True) == pytest.approx(by_hand, abs=1e-6)
    black = np.mean([10 * math.log10(1 / 0.25), 10 * math.log10(1 / 0.81)])
    assert background_psnr(frames, white_background=False) == pytest.approx(black, abs=1e-6)
    assert math.isnan(background_psnr(frames[:0], white_background=True))


def test_a_probe_scores_the_validation_views_at_its_own_width(monkeypatch):
    """The probe trains on the scene's frames and scores ``eval_views`` validation views at ``eval_resolution``."""
    from nerfpipe.config.nerf import FieldConfig, MemberRun, NeRFTrainConfig, StabilityConfig
    from nerfpipe.config.scenes import SceneLoadConfig
    from nerfpipe.pipeline import stability as probe_module
    loads = []

    def fake_load(cfg, scene, split, *, dynamic, max_frames=None, spread_frames=None):
        loads.append((split, cfg.resolution, max_frames))
        if split == "val":
            raise RuntimeError("loaded")              # stop before any training
    monkeypatch.setattr(probe_module, "load_split", fake_load)
    member = MemberRun(FieldConfig(), NeRFTrainConfig(eval_views=2), SceneLoadConfig(resolution=400))
    for width, expected in ((100, 100), (0, 400)):
        loads.clear()
        with pytest.raises(RuntimeError, match="loaded"):
            probe_module.stability_probe("static", "nerf5d", 1.0, probe_module.StabilityRun(
                member, StabilityConfig(steps=5, eval_resolution=width)))
        assert loads == [("train", 400, None), ("val", expected, 2)]

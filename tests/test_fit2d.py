import shutil

import numpy as np
import pytest
import torch

from nerfpipe.config.fit2d import Fit2DModelConfig, Fit2DTrainConfig
from nerfpipe.core.params import ConfigError
from nerfpipe.fit2d.fit import ImageField, fit_image, pixel_coordinates
from nerfpipe.image.io import load_source_image
from nerfpipe.training.logs import read_series

CPU = torch.device("cpu")


def _checker(size=16, square=2):
    yy, xx = np.mgrid[:size, :size]
    board = (((yy // square) + (xx // square)) % 2).astype(np.float32)
    return np.stack([board, 1 - board, 0.5 * np.ones_like(board)], axis=-1)


def test_pixel_coordinates_are_centres_in_unit_square():
    xy = pixel_coordinates(2, 4)
    assert xy.shape == (8, 2)
    assert xy[0].tolist() == pytest.approx([-0.75, -0.5])   # first row, first column
    assert xy[-1].tolist() == pytest.approx([0.75, 0.5])


def test_field_input_dims():
    assert ImageField(Fit2DModelConfig(layers=2, width=8, freqs=5, pe=True)).encoding.out_dim == 2 + 2 * 2 * 5
    assert ImageField(Fit2DModelConfig(layers=2, width=8, freqs=5, pe=False)).encoding.out_dim == 2


def test_same_seed_same_psnr_and_pe_beats_raw():
    img = _checker()
    train = Fit2DTrainConfig(epochs=30, batch_size=64, lr=3e-3, lr_final=3e-4, precision="fp32")
    pe = Fit2DModelConfig(layers=2, width=64, freqs=4, pe=True)
    a = fit_image(img, pe, train, seed=3, device=CPU, progress=False)
    b = fit_image(img, pe, train, seed=3, device=CPU, progress=False)
    assert a.psnr == b.psnr and np.array_equal(a.recon, b.recon)
    other = fit_image(img, pe, train, seed=4, device=CPU, progress=False)
    assert not np.array_equal(a.recon, other.recon)              # the seed is used
    raw = fit_image(img, Fit2DModelConfig(layers=2, width=64, freqs=4, pe=False), train, seed=3, device=CPU,
                    progress=False)
    assert a.psnr > raw.psnr + 3.0


def test_killed_run_resumes_to_same_result(tmp_path, monkeypatch):
    img = _checker()
    model = Fit2DModelConfig(layers=2, width=32, freqs=3, pe=True)
    train = Fit2DTrainConfig(epochs=6, batch_size=64, precision="fp32", log_every=1)
    full = fit_image(img, model, train, seed=1, device=CPU, progress=False)

    ckpt = tmp_path / "ckpt"
    calls = {"n": 0}
    real_step = torch.optim.Adam.step

    def dying_step(self, *a, **k):  # "kill" the process in epoch 4 (after 3 epoch checkpoints)
        calls["n"] += 1
        if calls["n"] == 3 * 4 + 2:
            raise KeyboardInterrupt
        return real_step(self, *a, **k)

    monkeypatch.setattr(torch.optim.Adam, "step", dying_step)
    with pytest.raises(KeyboardInterrupt):
        fit_image(img, model, train, seed=1, device=CPU, progress=False, resume_dir=ckpt, log_dir=tmp_path / "log")
    monkeypatch.setattr(torch.optim.Adam, "step", real_step)
    assert torch.load(ckpt / "checkpoint.pt", weights_only=False)["step"] == 3
    shutil.rmtree(tmp_path / "log")                  # DVC deletes the log output before rerunning the stage
    resumed = fit_image(img, model, train, seed=1, device=CPU, progress=False, resume_dir=ckpt,
                        log_dir=tmp_path / "log")
    assert resumed.psnr == pytest.approx(full.psnr, abs=1e-6)
    steps = read_series(tmp_path / "log", "train")["step"].tolist()
    assert steps == list(range(1, 6 * 4 + 1))   # the curve continues without duplicated rows


def test_image_source_errors(tmp_path):
    with pytest.raises(ConfigError, match="data.image: 'no_such_image' is neither"):
        load_source_image("no_such_image", 16)
    with pytest.raises(ConfigError, match="not found"):
        load_source_image("missing/file.png", 16)
    (tmp_path / "notes.png").write_text("not a png")
    with pytest.raises(ConfigError, match=r"data.image: '.*notes.png' is not a readable image"):
        load_source_image(str(tmp_path / "notes.png"), 16)
    img = load_source_image("camera", 24)   # grayscale becomes RGB
    assert img.shape == (24, 24, 3) and img.dtype == np.float32 and 0 <= img.min() <= img.max() <= 1

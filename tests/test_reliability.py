"""Reliability, as a user meets it: one-line errors (a traceback only under NERFPIPE_DEBUG), every bad param caught
before any data is read with its key path, writes that a kill cannot leave half done, a field of zero density that
renders the background exactly, and `dvc repro` stopping at check_params before any training."""
import copy
import math
import os
import subprocess
import sys

import pytest
import torch
import yaml

from nerfpipe.config.pipeline import check_all
from nerfpipe.core import files
from nerfpipe.core.params import ConfigError
from nerfpipe.nerf.render import render_rays
from tests.conftest import REPO

PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


def _set(params, path, value):
    node = params
    *parents, leaf = path.split(".")
    for p in parents:
        node = node[p]
    node[leaf] = value


# (key path, bad value, what the message must say): each a ConfigError raised by check_all, which reads no data
BAD_PARAMS = [
    ("nonsense", 1, r"params\.yaml: unknown section 'nonsense'"),
    ("data.static.colour", "red", r"data\.static\.colour: unknown key; allowed keys: source, resolution"),
    ("train_static.train.stepz", 10, r"train_static\.train\.stepz: unknown key"),
    ("train_static.variants.nerf5d.widht", 64, r"train_static\.variants\.nerf5d\.widht: unknown key"),
    ("weightmaps.delta.threshold.level", 0.5, r"weightmaps\.delta\.threshold\.level: unknown key"),
    ("finetune.mse.exponent", 0.4, r"finetune\.mse\.exponent: unknown key"),
    ("train_static.train.steps", "many", r"train_static\.train\.steps: got 'many' \(str\), expected an integer"),
    ("pretrain.train.steps", 0, r"pretrain\.train\.steps: got 0, allowed: >= 1"),
    ("finetune.train.batch_rays", -1, r"finetune\.train\.batch_rays: got -1, allowed: >= 1"),
    ("weightmaps.mse.patch", 0, r"weightmaps\.mse\.patch: got 0, allowed: >= 1"),
    ("data.static.resolution", 0, r"data\.static\.resolution: got 0, allowed: >= 8"),
    ("finetune.delta.mix", 1.5, r"finetune\.delta\.mix: got 1\.5, allowed: >= 0\.0 and <= 1\.0"),
    ("weightmaps.mse.exponent", math.nan, r"weightmaps\.mse\.exponent: got nan, expected a finite number"),
    ("train_static.variants.nerf5d.field", "nerf6d", r"train_static\.variants\.nerf5d\.field: got 'nerf6d', allowed"),
    ("train_static.defaults.point_sampler", "grid", r"point_sampler: got 'grid', allowed: 'hierarchical', 'occupancy'"),
    ("finetune.uniform.models", ["xnerf"], r"finetune\.uniform\.models\[0\]: 'xnerf' is not a pretrained model"),
    ("weightmaps.delta.threshold", {"method": "quantile", "value": 1.5},
     r"weightmaps\.delta\.threshold\.value: got 1\.5, a quantile must lie in \(0, 1\)"),
    ("finetune.eval_at", [2.0, 1.5], r"finetune\.eval_at: \[2\.0, 1\.5\] is not strictly increasing"),
    ("weightmaps.delta.model", "tnerf", r"weightmaps\.delta\.model: 'tnerf' is a 'tnerf' field without a deformation"),
    ("finetune.start_seeds", [0, 7],
     r"finetune\.start_seeds\[1\]: 7 is not a pretrained seed \(pretrain\.seeds\); defined: 0, 1"),
    ("finetune.start_seeds", "zero", r"finetune\.start_seeds: got 'zero', expected a list of an integer"),
    ("finetune.start_seeds", [0, 0], r"finetune\.start_seeds: \[0, 0\] has repeated entries"),
    ("stability.static", ["dnerf"], r"stability\.static\[0\]: 'dnerf' is not a member of train_static"),
    ("pretrain.models.dnerf.deform_width", None, r"pretrain\.models\.dnerf\.deform_width: missing; field .dnerf. needs it"),
    ("pretrain.models.dnerf.deform_head_init", "normal",
     r"pretrain\.models\.dnerf\.deform_head_init: got 'normal', expected one of 'uniform', 'zero'"),
    ("pretrain.models.tnerf.deform_head_init", "zero",
     r"pretrain\.models\.tnerf\.deform_head_init: only dnerf use it; remove it for field 'tnerf'"),
    ("capacity.static.member", "nerf9d", r"capacity\.static\.member\[0\]: 'nerf9d' is not a member of train_static"),
    ("capacity.dynamic.candidates.tiny.field", "dnerf",
     r"capacity\.dynamic\.candidates\.tiny\.field: a candidate sizes .* cannot change its kind"),
    ("capacity.static.candidates.tiny.depth", 0, r"capacity\.static\.candidates\.tiny\.depth: got 0, allowed: >= 1"),
    ("capacity.tolerance_db", -1, r"capacity\.tolerance_db: got -1\.0, allowed: >= 0\.0"),
    ("train_static.variants.nerf5d", {"model": "auto", "width": 64},
     r"train_static\.variants\.nerf5d: `model: auto` takes the capacity stage's choice whole; remove width"),
    ("pretrain.models.tnerf", {"model": "auto"}, r"capacity\.dynamic\.member: 'tnerf' is `model: auto` itself"),
]


@pytest.mark.parametrize("path, value, message", BAD_PARAMS, ids=[b[0] for b in BAD_PARAMS])
def test_bad_params_name_the_key_and_what_is_allowed(path, value, message):
    params = copy.deepcopy(PARAMS)
    _set(params, path, value)
    with pytest.raises(ConfigError, match=message):
        check_all(params)


def test_the_committed_params_pass():
    assert "finetune" in check_all(copy.deepcopy(PARAMS))


def _stage(args, env=None, cwd=REPO):
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, **(env or {})})


def test_a_stage_says_a_config_error_in_one_line(tmp_path):
    params = copy.deepcopy(PARAMS)
    params["train_static"]["train"]["steps"] = 0
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    args = ["stages.train", "--group", "static", "--member", "nerf5d", "--seed", "0", "--params", str(path)]
    plain = _stage(args)
    assert plain.returncode == 2
    assert plain.stderr.splitlines()[0] == ("stage train: error: train_static.train.steps: got 0, "
                                            "allowed: >= 1 and <= 10000000")
    assert "Traceback" not in plain.stderr
    debug = _stage(args, env={"NERFPIPE_DEBUG": "1"})
    assert debug.returncode != 0 and "Traceback" in debug.stderr and "ConfigError" in debug.stderr


def test_a_missing_scene_is_one_line_naming_the_folder(tmp_path):
    # a workspace without the scene folder (no make_scene run there): the evaluation names the folder it looked for
    res = _stage(["stages.evaluate", "--group", "static", "--params", str(REPO / "params.yaml")], cwd=tmp_path,
                 env={"PYTHONPATH": str(REPO)})
    assert res.returncode == 2 and "data/scenes/static: scene folder not found" in res.stderr.splitlines()[0]


@pytest.mark.parametrize("writer", ["json", "torch"])
def test_a_write_that_fails_half_way_leaves_the_previous_file(tmp_path, monkeypatch, writer):
    path = tmp_path / ("m.json" if writer == "json" else "c.pt")
    save = (lambda obj: files.write_json(obj, path)) if writer == "json" else (lambda obj: files.atomic_torch_save(obj, path))
    save({"psnr": 20.0, "weights": [1, 2, 3]})
    before = path.read_bytes()
    real = os.fsync

    def dies(fd):      # the bytes are in the temporary file; the process dies before it is synced and renamed
        raise KeyboardInterrupt("killed mid-write")

    monkeypatch.setattr(os, "fsync", dies)
    with pytest.raises(KeyboardInterrupt):
        save({"psnr": 99.0, "weights": list(range(10_000))})
    monkeypatch.setattr(os, "fsync", real)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]        # no temporary file left behind


def test_non_finite_numbers_never_reach_a_metrics_file(tmp_path):
    files.write_json({"psnr": float("nan"), "ssim": float("inf"), "ok": 1.0}, tmp_path / "m.json")
    assert (tmp_path / "m.json").read_text().split() == ['{', '"psnr":', 'null,', '"ssim":', 'null,', '"ok":', '1.0', '}']


class _Empty:
    uses_directions = False
    uses_time = False

    def __call__(self, x, d, t):
        return torch.rand(x.shape[0], 3), torch.zeros(x.shape[0])


@pytest.mark.parametrize("white", [True, False])
def test_a_field_of_zero_density_renders_the_background_exactly(white):
    g = torch.Generator().manual_seed(0)
    o, d = torch.randn(32, 3, generator=g), torch.randn(32, 3, generator=g)
    out = render_rays(o, d, near=2.0, far=6.0, coarse=_Empty(), n_coarse=16, n_fine=8, perturb=True, generator=g,
                      white_background=white)
    for key in ("coarse", "fine"):
        assert torch.equal(out[key]["rgb"], torch.full((32, 3), 1.0 if white else 0.0))
        assert torch.equal(out[key]["acc"], torch.zeros(32))

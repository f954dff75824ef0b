"""The four recipes of docs/ARCHITECTURE.md, kept true: a field, a pixel sampler, a metric and a report section are
each one class or function plus one registry entry, and the pipeline takes them from there (configs, check_params,
the training and fine-tuning stages, verdicts, tables and the report's numbering)."""
from __future__ import annotations

import copy
import shutil

import numpy as np
import pytest
import torch
import yaml
from torch import nn

from nerfpipe.config.nerf import EvalConfig, FieldConfig
from nerfpipe.config.pipeline import check_all
from nerfpipe.core.params import ConfigError, build
from nerfpipe.data.models import FINETUNE_FILE, load_model, snapshot_file
from nerfpipe.evaluation import verdicts
from nerfpipe.image import metrics
from nerfpipe.nerf import fields, pixel_samplers
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.cli import stage_main
from nerfpipe.reporting import sections
from nerfpipe.reporting.inputs import Inputs
from nerfpipe.reporting.markdown import column_digits
from nerfpipe.reporting.report import build_report
from tests.conftest import REPO

PARAMS = yaml.safe_load((REPO / "params.yaml").read_text())


class TinyField(nn.Module):
    """x -> width ReLU -> (rgb, sigma): a field in a dozen lines."""
    uses_directions = False
    uses_time = False

    def __init__(self, width: int = 8):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(3, width), nn.ReLU(), nn.Linear(width, 4))

    def forward(self, x, d=None, t=None):
        out = self.net(x.float())
        return torch.sigmoid(out[..., :3]), torch.relu(out[..., 3])


def _workspace(tmp_path, monkeypatch, scene, group: str, params: dict):
    """A workspace with the group's scene in place and ``params`` as its params file; the cwd."""
    shutil.copytree(scene, tmp_path / paths.scene_dir(group))
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    monkeypatch.chdir(tmp_path)
    return tmp_path / "params.yaml"


def _tiny_training(params: dict, steps: int = 6) -> dict:
    params = copy.deepcopy(params)
    params["nerf"]["train"].update(batch_rays=32, precision="fp32", chunk=1024)
    params["nerf"]["field"].update(n_coarse=16, grid_resolution=8)
    for section in ("train_static", "pretrain"):
        params[section]["train"].update(steps=steps, eval_every=steps, checkpoint_every=steps)
    params["data"]["static"]["resolution"] = params["data"]["dynamic"]["resolution"] = 24
    params["finetune"].update(seeds=[0], eval_at=[1.5])
    for section in ("eval_static", "eval_pretrain", "eval_finetune"):     # MS-SSIM and VIF need >= 44 / 41 px
        params[section]["perceptual"] = ["detail"]
    return params


def test_a_field_is_a_class_and_a_registry_entry(tmp_path, monkeypatch, tiny_static_scene):
    # 1. the class (its own module in nerfpipe/nerf/fields/), 2. its entry in FIELDS; then params name it
    monkeypatch.setitem(fields.FIELDS, "tiny", fields.FieldKind("tiny", "static", TinyField, {"width": "width"},
                                                                "a one-layer field"))
    params = _tiny_training(PARAMS)
    params["train_static"]["variants"] = {"tiny": {"field": "tiny", "width": 12}}
    params["capacity"]["static"] = {"member": "tiny", "candidates": {"default": {}}}
    params["stability"]["static"] = []
    assert "train_static" in check_all(params)                   # check_params knows it from the registry
    with pytest.raises(ConfigError, match=r"\.field: 'tiny' does not fit this stage"):
        check_all({**params, "pretrain": {**params["pretrain"], "models": {"t": {"field": "tiny"}}}})
    path = _workspace(tmp_path, monkeypatch, tiny_static_scene, "static", params)
    from stages import train
    stage_main(train.parser, train.configure, train.run,
               ["--group", "static", "--member", "tiny", "--seed", "0", "--params", str(path)])
    model, _ = load_model(paths.RunLayout.of("train_static", "tiny", 0).out, torch.device("cpu"))
    assert isinstance(model.coarse, TinyField) and model.coarse.net[0].out_features == 12
    assert model.parameter_count() == (3 * 12 + 12) + (12 * 4 + 4)


class EveryOtherFrame(pixel_samplers.PixelSampler):
    """Pixels of even frames only."""
    kind = "even_frames"

    def __init__(self, bank, batch, generator):
        super().__init__(bank.n_pixels, batch, generator, bank.rays_o.device)
        self.pool = torch.nonzero(bank.frame % 2 == 0).reshape(-1)

    def _draw(self):
        return self.pool[torch.randint(self.pool.numel(), (self.batch,), generator=self.generator)]


def test_a_pixel_sampler_is_a_class_and_a_registry_entry(tmp_path, monkeypatch, tiny_dynamic_scene):
    # 1. the class, 2. its SamplerKind entry (its knobs, its weight map: none here); 3. `finetune.<name>` in params
    # and its finetune_<name> stage in dvc.yaml (a copy of finetune_uniform's, with the sampler's name)
    kind = pixel_samplers.SamplerKind("even_frames", pixel_samplers.NoKnobs, None, (),
                                      lambda bank, batch, gen, knobs, maps: EveryOtherFrame(bank, batch, gen))
    monkeypatch.setitem(pixel_samplers.SAMPLERS, "even_frames", kind)
    params = _tiny_training(PARAMS)
    params["pretrain"]["models"] = {"tnerf": params["pretrain"]["models"]["tnerf"]}
    params["capacity"]["dynamic"] = {"member": "tnerf", "candidates": {"default": {}}}
    params["stability"]["dynamic"] = []
    params["weightmaps"]["mse"]["model"] = params["weightmaps"]["delta"]["model"] = "tnerf"
    params["finetune"]["train"].update(batch_rays=32, precision="fp32", chunk=1024)
    for sampler in ("uniform", "mse", "delta"):
        params["finetune"][sampler]["models"] = []
    params["finetune"]["even_frames"] = {"models": ["tnerf"]}
    with pytest.raises(ConfigError, match=r"weightmaps\.delta\.model: 'tnerf' is a 'tnerf' field"):
        check_all(params)                                         # the sections are read from the registry
    params["pretrain"]["models"]["dnerf"] = PARAMS["pretrain"]["models"]["dnerf"]
    params["weightmaps"]["delta"]["model"] = "dnerf"
    assert "finetune" in check_all(params)
    path = _workspace(tmp_path, monkeypatch, tiny_dynamic_scene, "dynamic", params)
    from stages import finetune, train
    stage_main(train.parser, train.configure, train.run,
               ["--group", "dynamic", "--member", "tnerf", "--seed", "0", "--params", str(path)])
    drawn = []
    real_draw = EveryOtherFrame._draw
    monkeypatch.setattr(EveryOtherFrame, "_draw", lambda self: drawn.append(real_draw(self)) or drawn[-1])
    stage_main(finetune.parser, finetune.configure, finetune.run,
               ["--sampler", "even_frames", "--model", "tnerf", "--start-seed", "0", "--seed", "0",
                "--params", str(path)])
    run_dir = paths.RUNS / "finetune" / "tnerf-even_frames-from0-0"
    record = yaml.safe_load((run_dir / FINETUNE_FILE).read_text())
    assert record["sampler"] == "even_frames" and record["step"] == 9 and list(record["steps"]) == ["9"]
    model, info = load_model(snapshot_file(run_dir, 9), torch.device("cpu"))
    assert info["step"] == 9 and model.all_finite()
    pixels_per_frame = 24 * 24
    assert len(drawn) == 3 and all(((d // pixels_per_frame) % 2 == 0).all() for d in drawn)


def test_a_metric_is_a_function_and_a_registry_entry(monkeypatch):
    # 1. the function, 2. its Metric entry; then a `perceptual` list names it
    def mean_abs_closeness(pred, target) -> float:
        return 1.0 - float(np.mean(np.abs(np.asarray(pred) - np.asarray(target))))
    monkeypatch.setitem(metrics.METRICS, "l1", metrics.Metric("l1", mean_abs_closeness, floor=0.01, digits=3,
                                                              min_size=1, perceptual=True))
    cfg = build(EvalConfig, {"perceptual": ["l1", "msssim"]}, "eval_static")
    assert cfg.perceptual == ("l1", "msssim")
    with pytest.raises(ConfigError, match=r"eval_static\.perceptual\[0\]: got 'l2'"):
        build(EvalConfig, {"perceptual": ["l2"]}, "eval_static")
    img = np.full((48, 48, 3), 0.5)
    assert metrics.perceptual(img + 0.1, img, ("l1",)) == {"l1": pytest.approx(0.9)}
    assert verdicts.floor_for("l1_moving") == 0.01 and column_digits("l1") == 3
    # 3 digits from the entry; half-width t(0.975, 1 df) = 12.706 times the standard error 0.05
    assert verdicts.fmt(verdicts.difference([0.5, 0.6], [0.4, 0.4], "l1"), "l1").startswith(
        "+0.150, 95 % CI [-0.485, +0.785], 2 seeds")


def test_a_report_section_is_a_function_and_an_entry_of_the_list(tmp_path, monkeypatch):
    inp = Inputs(*(tmp_path / name for name in ("tables", "metrics", "logs", "figures", "capacity")))
    added = sections.Section("Numbers that matter", lambda inp, cfg: ["Forty-two.", ""])
    monkeypatch.setattr(sections, "SECTIONS", (*sections.SECTIONS[:2], added, *sections.SECTIONS[2:]))
    import nerfpipe.reporting.report as report
    monkeypatch.setattr(report, "SECTIONS", sections.SECTIONS)
    text = build_report(inp, {})
    headings = [line for line in text.splitlines() if line.startswith("## ") and line[3:4].isdigit()]   # numbered
    assert headings[2] == "## 3. Numbers that matter" and "Forty-two." in text
    assert [int(h.split(".")[0][3:]) for h in headings] == list(range(1, len(headings) + 1))


def test_a_field_knob_no_kind_reads_is_refused():
    with pytest.raises(ConfigError, match=r"m\.plane_channels: only planes, kplanes and planes_deform use it; "
                                          r"remove it for field 'nerf5d'"):
        build(FieldConfig, {**PARAMS["nerf"]["field"], "field": "nerf5d", "plane_channels": 4}, "m")

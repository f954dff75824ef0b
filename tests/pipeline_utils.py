"""Run the real dvc.yaml in a temporary copy of the repo with tiny params."""
from __future__ import annotations

import copy
import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from nerfpipe.pipeline.workspace import copy_workspace
from tests.conftest import REPO

TINY_TRAIN = dict(steps=6, batch_rays=64, precision="fp32", eval_every=3, eval_views=1, checkpoint_every=2,
                  log_every=2, chunk=1024, grid_update_every=2)
TINY_FIELD = dict(depth=2, width=16, skips=[], n_coarse=16, grid_resolution=8)
TINY_EVAL = dict(precision="fp32", chunk=1024, max_views=0, gif_frames=2, gif_resolution=16)


def copy_repo(dest: Path) -> Path:
    return copy_workspace(REPO, dest)


def tiny_params(p: dict, seeds: list[int] | None = None) -> None:
    """Shrink every stage of params.yaml to seconds (keys and structure as committed)."""
    seeds = [0] if seeds is None else seeds
    for key in ("static", "dynamic"):
        p["data"][key].update(resolution=16, n_train=12, n_val=2, n_test=2, supersample=1)
    p["data"]["image"], p["data"]["image_size"] = "checkerboard", 32
    p["ablate2d"]["seeds"] = seeds
    p["ablate2d"]["train"].update(epochs=25, batch_size=128, lr=3e-3, lr_final=3e-4, precision="fp32", log_every=4)
    p["ablate2d"]["configs"] = {"pe": {"layers": 2, "width": 64, "freqs": 5, "pe": True},
                                "nope": {"layers": 2, "width": 64, "freqs": 5, "pe": False}}
    for stage in ("train_static", "pretrain"):
        p[stage]["seeds"] = seeds
        p[stage]["train"].update(TINY_TRAIN)
        p[stage]["defaults"].update(TINY_FIELD)
    if "nerf5d_hier" in p["train_static"]["variants"]:         # commented out in the default params
        p["train_static"]["variants"]["nerf5d_hier"].update(n_coarse=8, n_fine=8)
    # the report's two models only (a further D-NeRF member, as params.yaml may list, takes the same path)
    p["pretrain"]["models"] = {name: p["pretrain"]["models"][name] for name in ("tnerf", "dnerf")}
    p["pretrain"]["models"]["dnerf"].update(deform_depth=2, deform_width=16)
    for stage in ("eval_static", "eval_pretrain"):
        p[stage].update(TINY_EVAL)
    p["weightmaps"]["mse"].update(patch=4, chunk=1024)
    # the tiny models are too faint for the default mask's "rays that hit matter" (opacity > 0.5): it would be empty
    # and `finetune.delta.mix` would change nothing; the report's sum of |dx| marks the frames after t = 0
    p["weightmaps"]["delta"].update(n_samples=8, chunk=1024, precision="fp32", mask="report")
    p["finetune"]["seeds"] = seeds
    p["finetune"]["start_seeds"] = seeds[:1]                 # one pretrained start (a test adds the second)
    p["finetune"]["eval_at"] = [1.5, 2.0]                     # steps 9 and 12 after 6 of pretraining
    p["finetune"]["train"].update(batch_rays=64, precision="fp32", log_every=1, checkpoint_every=2, chunk=1024,
                                  grid_update_every=2)
    p["eval_finetune"].update(precision="fp32", chunk=1024, crop=8)
    p["eval_finetune"]["perceptual"] = ["detail"]            # MS-SSIM / VIF need >= 44 / 41 px; tiny frames are 16
    for stage in ("eval_static", "eval_pretrain"):
        p[stage]["perceptual"], p[stage]["crop"] = ["detail"], 8
    p["stability"].update(steps=6, lr_scales=[1, 64], static=["nerf3d"], dynamic=["tnerf"])
    p["capacity"]["steps"] = 6
    for group in ("static", "dynamic"):
        p["capacity"][group]["candidates"] = {"narrow": {"width": 8}, "default": {}}


# Three static members instead of four, one of them hierarchical with a fine network (the report's exact 5D NeRF).
TINY_STATIC_VARIANTS = {
    "nerf5d": {"field": "nerf5d", "point_sampler": "hierarchical", "n_coarse": 8, "n_fine": 8, "fine_network": True},
    "nerf3d": {"field": "nerf3d"},
    "nerf5d_nope": {"field": "nerf5d_nope", "point_sampler": "hierarchical", "n_coarse": 8, "n_fine": 8},
    "planes": {"field": "planes", "plane_resolutions": [8, 16], "plane_channels": 4, "depth": 1, "width": 16,
               "skips": [], "lr_scale": 2.5}}


def tiny_run_params(p: dict) -> None:
    """The params of the shared tiny run (conftest.py ``tiny_run``): every stage, one seed, four static members."""
    tiny_params(p)
    p["train_static"]["variants"] = copy.deepcopy(TINY_STATIC_VARIANTS)


@dataclass(frozen=True)
class TinyRun:
    """A repo in which the whole pipeline ran once on tiny params and was committed, and what that run printed."""
    repo: Path
    stdout: str


def copy_run(run: TinyRun, dest: Path) -> Path:
    """A copy of ``run.repo`` with its git history, dvc.lock, outputs and DVC cache: a test starts from its results
    and runs only what its own edits make stale."""
    shutil.copytree(run.repo, dest, symlinks=True)
    return dest


def git_commit(repo: Path, message: str) -> None:
    run = lambda *a: subprocess.run(["git", *a], cwd=repo, check=True, capture_output=True, text=True)
    run("add", "-A")
    run("-c", "user.name=nerfpipe tests", "-c", "user.email=tests@nerfpipe.invalid", "commit", "-q", "-m", message)


def env_for(repo: Path) -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["DVC_NO_ANALYTICS"] = "1"
    env["PYTHONUNBUFFERED"] = "1"
    env.pop("PYTHONPATH", None)            # `python -m stages.x` imports the copy's own nerfpipe (cwd first)
    return env


def dvc(repo: Path, *args: str, check: bool = True, env: dict | None = None) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "dvc", *args], cwd=repo, env={**env_for(repo), **(env or {})},
                          capture_output=True, text=True)
    if check and proc.returncode != 0:
        raise AssertionError(f"dvc {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


# check_params reads every section, so it reruns (a few seconds, no data) on any params edit; its output is the
# same for every valid edit, so nothing downstream reruns because of it. The helpers leave it out unless asked.
CHECK_STAGE = "check_params"


def ran_stages(output: str, with_check: bool = False) -> list[str]:
    ran = [line.split("'")[1] for line in output.splitlines() if line.startswith("Running stage '")]
    return ran if with_check else [s for s in ran if s != CHECK_STAGE]


def stale_stages(repo: Path, *targets: str, with_check: bool = False) -> set[str]:
    stale = set(json.loads(dvc(repo, "status", *targets, "--with-deps", "--json").stdout))
    return stale if with_check else stale - {CHECK_STAGE}


def lock_hash(repo: Path, stage: str, out: str) -> str:
    lock = yaml.safe_load((repo / "dvc.lock").read_text())["stages"][stage]
    return next(o["md5"] for o in lock["outs"] if o["path"] == out)


def edit_params(repo: Path, edit) -> None:
    path = repo / "params.yaml"
    params = yaml.safe_load(path.read_text())
    edit(params)
    path.write_text(yaml.safe_dump(params, sort_keys=False))

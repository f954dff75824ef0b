"""Profiles: a folder under profiles/ with its own params.yaml runs the root pipeline's stages (its dvc.yaml is the
root's, written by `python -m tests.dvc_checks --write-deps`), with its outputs and lock in that folder and the
repository's code."""
from __future__ import annotations

import json

import pytest
import yaml

from tests import dvc_checks
from tests.conftest import REPO
from tests.pipeline_utils import copy_repo, dvc, git_commit, ran_stages, tiny_run_params


def _stages(text: str) -> dict:
    return yaml.safe_load(text)["stages"]


def test_a_profile_runs_the_root_stages_with_the_code_two_levels_up():
    root = (REPO / "dvc.yaml").read_text()
    profile = _stages(dvc_checks.profile_pipeline(root, "../.."))
    assert profile.keys() == _stages(root).keys()
    for name, stage in _stages(root).items():
        body, mine = stage.get("do", stage), profile[name].get("do", profile[name])
        assert mine["cmd"] == "PYTHONPATH=../.. " + body["cmd"]
        up = [d.removeprefix("../../") if d.startswith("../../") else "!" + d for d in mine.get("deps", [])]
        # the code deps point up, every other dep (the profile's own data, runs, metrics) stays put
        assert up == [d if d.startswith(("stages/", "nerfpipe/")) else "!" + d for d in body.get("deps", [])]
        assert mine.get("outs") == body.get("outs") and mine.get("params") == body.get("params")


def test_a_stale_profile_is_named_and_rewritten(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    profile = repo / "profiles" / "demo"
    profile.mkdir(parents=True)
    (profile / "params.yaml").write_text((repo / "params.yaml").read_text())
    assert dvc_checks.profile_problems(repo) == [
        "profiles/demo/dvc.yaml: not the root dvc.yaml's stages (python -m tests.dvc_checks --write-deps rewrites it)"]
    assert dvc_checks.write_profiles(repo) == ["profiles/demo"]
    assert dvc_checks.profile_problems(repo) == [] and dvc_checks.write_profiles(repo) == []
    root = repo / "dvc.yaml"
    root.write_text(root.read_text().replace("      - nerfpipe/nerf\n", "", 1))      # the root moved on
    assert [p for p in dvc_checks.profile_problems(repo) if "profiles/demo/" in p] == [
        "profiles/demo/dvc.yaml: not the root dvc.yaml's stages (python -m tests.dvc_checks --write-deps rewrites it)"]


def test_the_committed_profiles_follow_the_root_pipeline():
    assert dvc_checks.profile_problems(REPO) == []


@pytest.mark.slow
def test_a_profile_keeps_its_outputs_and_lock_in_its_folder(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    profile = repo / "profiles" / "tiny"
    profile.mkdir(parents=True)
    params = yaml.safe_load((repo / "params.yaml").read_text())
    tiny_run_params(params)
    (profile / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    dvc_checks.write_profiles(repo)
    git_commit(repo, "a tiny profile")
    ran = ran_stages(dvc(profile, "repro", "eval_static").stdout)
    assert {"make_scene@static", "train_static@nerf5d-0", "eval_static"} <= set(ran)
    assert (profile / "metrics" / "static" / "nerf5d-0.json").is_file() and (profile / "dvc.lock").is_file()
    assert (profile / "runs" / "train_static" / "nerf5d-0").is_dir()
    assert not any((repo / d).exists() for d in ("metrics", "runs", "data", "dvc.lock"))
    assert json.loads(dvc(profile, "status", "eval_static", "--json").stdout) == {}
    # the code is the repository's: editing a root module the evaluation imports makes it stale
    scoring = repo / "nerfpipe" / "evaluation" / "scoring.py"
    scoring.write_text(scoring.read_text() + "\n# an edit\n")
    stale = json.loads(dvc(profile, "status", "eval_static", "--json").stdout)
    assert "eval_static" in stale, stale


OVERRIDE_MAPS = ("train_static.train", "train_static.defaults", "pretrain.train", "pretrain.defaults")


def _keys(node, prefix=""):
    """Every key path of a params tree, members' override maps excluded (a member may set any field key)."""
    if not isinstance(node, dict):
        return set()
    out = set()
    for k, v in node.items():
        path = f"{prefix}{k}"
        out.add(path)
        # override maps: a member, or a group's train / defaults over nerf.train / nerf.field, may set any key
        if path not in OVERRIDE_MAPS and not path.endswith(("variants", "models", "candidates", "configs")):
            out |= _keys(v, path + ".")
    return out


@pytest.mark.parametrize("profile", dvc_checks.profile_dirs(REPO), ids=lambda p: p.name)
def test_a_committed_profile_has_the_roots_keys_and_passes_every_check_in_its_folder(profile, monkeypatch):
    import yaml as _yaml

    from nerfpipe.config.pipeline import check_all
    from nerfpipe.core.params import load_params
    root_keys = _keys(_yaml.safe_load((REPO / "params.yaml").read_text()))
    mine = _keys(_yaml.safe_load((profile / "params.yaml").read_text()))
    assert sorted(root_keys - mine) == [] and sorted(mine - root_keys) == []
    if not (REPO.parent / "shared" / "datasets").is_dir():
        pytest.skip("../shared/datasets (the real scenes a profile may read) is absent")
    monkeypatch.chdir(profile)                   # data paths are relative to the profile's folder
    check_all(load_params(profile / "params.yaml"))

"""dvc.yaml stays true to the code: each stage depends on every nerfpipe file its script imports (directly or not)
and on exactly the params its code reads, so a cached result always matches the code and params behind it."""
from __future__ import annotations

import re
import subprocess

import yaml

from tests import dvc_checks
from tests.conftest import REPO
from tests.dvc_checks import dependency_problems, orphan_results, params_problems
from tests.pipeline_utils import copy_repo


def test_every_stage_depends_on_its_import_closure():
    assert dependency_problems(REPO) == [], "rewrite the code deps: python -m tests.dvc_checks --write-deps"


def test_every_stage_declares_exactly_the_params_it_reads():
    assert params_problems(REPO) == []


def test_every_result_file_is_written_by_a_stage():
    assert orphan_results(REPO) == []


def test_no_lock_entry_outlives_its_stage():
    # DVC parses and rewrites the whole lock after every stage it runs, so a dead entry costs every stage time
    for folder in [REPO, *dvc_checks.profile_dirs(REPO)]:
        dvcfile = (folder / "dvc.yaml").relative_to(REPO).as_posix()
        assert dvc_checks.stale_lock_stages(REPO, dvcfile) == [], "python -m tests.dvc_checks --prune-lock"


def test_a_stale_lock_entry_is_caught_and_pruned(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    lock = repo / "dvc.lock"
    text = (REPO / "dvc.lock").read_text()           # the copy starts without a lock
    entry = re.search(r"\n  table2d:\n.*?(?=\n  [a-z_0-9@-]+:\n)", text, re.S).group(0)
    lock.write_text(text + entry.replace("  table2d:", "  table2d_removed:", 1) + "\n")
    assert dvc_checks.stale_lock_stages(repo) == ["table2d_removed"]
    assert dvc_checks.prune_lock(repo) == ["table2d_removed"]
    assert dvc_checks.stale_lock_stages(repo) == []
    pruned = yaml.safe_load(lock.read_text())["stages"]
    assert pruned == yaml.safe_load(text)["stages"]          # every live entry kept as it was


def test_a_left_over_metrics_file_is_caught(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    stray = repo / "metrics/capacity/dynamic-huge.json"
    stray.parent.mkdir(parents=True, exist_ok=True)
    stray.write_text("{}")
    assert orphan_results(repo) == ["metrics/capacity/dynamic-huge.json: no stage of dvc.yaml writes it"]


def test_a_removed_dependency_line_is_caught(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    text = (repo / "dvc.yaml").read_text()
    # drop the NeRF layer's folder from the static training stage only
    block = re.search(r"  train_static:\n.*?\n\n", text, re.S).group(0)
    (repo / "dvc.yaml").write_text(text.replace(block, block.replace("      - nerfpipe/nerf\n", "", 1)))
    problems = dependency_problems(repo)
    assert problems and all(p.startswith("train_static@") for p in problems)
    assert any("imports nerfpipe/nerf/render/renderer.py but no dep covers it" in p for p in problems)


def test_an_over_declared_param_is_caught(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    text = (repo / "dvc.yaml").read_text()
    block = re.search(r"  pretrain:\n.*?\n\n", text, re.S).group(0)
    edited = block.replace("      - data.dynamic.white_background\n",
                           "      - data.dynamic.white_background\n      - data.dynamic.test_split\n", 1)
    (repo / "dvc.yaml").write_text(text.replace(block, edited))
    problems = params_problems(repo)
    assert problems and all("declares data.dynamic.test_split but never reads it" in p for p in problems)
    params = yaml.safe_load((repo / "params.yaml").read_text())["pretrain"]
    assert {p.split(":")[0] for p in problems} == {f"pretrain@{model}-{seed}" for model in params["models"]
                                                   for seed in params["seeds"]}


def test_the_committed_results_and_deps_match_dvc_lock():
    """What a fresh clone's `dvc status` would call changed among the files git holds (`make check`): nothing."""
    assert dvc_checks.lock_problems(REPO) == []


def test_an_edited_committed_result_and_an_edited_dep_are_caught(tmp_path):
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", str(REPO), str(clone)], check=True)
    metric = next(iter(sorted((clone / "metrics" / "static").glob("*.json"))))
    metric.write_text(metric.read_text().replace("{", '{"edited": 1, ', 1))
    (clone / "nerfpipe" / "image" / "metrics.py").write_text(
        (clone / "nerfpipe" / "image" / "metrics.py").read_text() + "\n# an edit\n")
    problems = dvc_checks.lock_problems(clone)
    # eval_static's metrics are one folder out
    assert any(p.endswith("changed outs metrics/static: modified") for p in problems), problems
    assert any("changed deps nerfpipe/image/metrics.py: modified" in p for p in problems), problems

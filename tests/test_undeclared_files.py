"""No stage reads a repository file it does not declare (a dep, params.yaml for its params, or its own out) or
writes one that is not its out: every stage process of the shared tiny pipeline run recorded the files it opened
(tests/audit/sitecustomize.py, a sys.addaudithook on `open`). An undeclared input would give silently stale results:
DVC would not rerun the stage when it changes."""
import copy

import pytest

from tests.dvc_checks import audit_records, stage_outputs, stage_records, undeclared_files
from tests.pipeline_utils import CHECK_STAGE, ran_stages

pytestmark = pytest.mark.slow


def _stages(repo):
    outs = {}
    for name, out in stage_outputs(repo):
        outs.setdefault(name, []).append(out)
    return [{**s, "outs": outs.get(s["name"], [])} for s in stage_records(repo)]


def test_every_stage_of_the_tiny_run_touches_only_its_deps_and_outs(tiny_run):
    records = audit_records(tiny_run.repo.parent / "audit")
    problems, seen = undeclared_files(tiny_run.repo, records)
    assert problems == []
    assert seen == set(ran_stages(tiny_run.stdout)) | {CHECK_STAGE}     # every stage that ran was audited


def test_a_missing_data_dep_and_an_undeclared_write_are_caught(tiny_run):
    records = audit_records(tiny_run.repo.parent / "audit")
    stages = _stages(tiny_run.repo)
    broken = copy.deepcopy(stages)
    for stage in broken:
        if stage["name"].startswith("train_static@"):
            stage["deps"] = [d for d in stage["deps"] if not d.startswith("data/scenes/static")]
        if stage["name"] == "eval_static":
            stage["outs"] = [o for o in stage["outs"] if not o.startswith("metrics/static")]
    problems, _ = undeclared_files(tiny_run.repo, records, broken)
    assert any(p.startswith("train_static@") and "read data/scenes/static/" in p for p in problems), problems
    assert any(p.startswith("eval_static: wrote metrics/static/") for p in problems), problems
    assert undeclared_files(tiny_run.repo, records, stages)[0] == []

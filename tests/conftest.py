from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from nerfpipe.core.runtime import usable_cores

REPO = Path(__file__).resolve().parents[1]
# ../shared/datasets beside the checkout (CI has it too); NERFPIPE_SHARED overrides.
SHARED_DATASETS = Path(os.environ.get("NERFPIPE_SHARED", REPO.parent / "shared")) / "datasets"


def pytest_xdist_auto_num_workers(config) -> int:
    """`-n auto` (pyproject's addopts): a worker per core, at most 4 (the end-to-end tests, a few long ones, are what
    bound the suite; more workers only split the cores thinner)."""
    return max(1, min(4, usable_cores()))


# Modules in the order xdist hands them out (pyproject: --dist loadscope --no-loadscope-reorder), longest first, so
# that two workers finish together (longest-first scheduling). test_pipeline_nerf goes first because it builds the
# shared tiny run (about 190 s on 2 busy cores) that the other pipeline modules copy; the next two need no tiny run
# (test_dynamic 130 s, test_default_params 110 s), so the second worker is busy until the run is there instead of
# waiting for it. Then test_pipeline_full 220, test_remote_and_experiments 200, test_pipeline_reliability 195,
# test_pipeline_2d 60, test_train 25; every other module under 20. Modules not named keep their file order after.
LONGEST_FIRST = ("test_pipeline_nerf", "test_dynamic", "test_default_params", "test_pipeline_full",
                 "test_remote_and_experiments", "test_pipeline_reliability", "test_pipeline_2d", "test_train")


def pytest_collection_modifyitems(config, items) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.module.__name__.rpartition(".")[2], len(rank)))   # stable


def pytest_configure(config) -> None:
    """Under xdist the workers share the cores: each trains, and lets its stages train, on its share of them."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if workers > 1:
        os.environ.setdefault("NERFPIPE_THREADS", str(max(1, usable_cores() // workers)))
        import torch
        torch.set_num_threads(int(os.environ["NERFPIPE_THREADS"]))


class RecordingField:
    """A field that records the number of points of every call, then defers to ``inner``."""

    def __init__(self, inner):
        self.inner, self.calls = inner, []
        self.uses_directions, self.uses_time = inner.uses_directions, inner.uses_time

    def __call__(self, x, d, t):
        self.calls.append(x.shape[0])
        return self.inner(x, d, t)


@pytest.fixture
def shared_datasets() -> Path:
    if not SHARED_DATASETS.is_dir():
        pytest.skip(f"real datasets not found at {SHARED_DATASETS} (set NERFPIPE_SHARED to the folder holding datasets/)")
    return SHARED_DATASETS


def _tiny_scene(base: Path, dynamic: bool) -> Path:
    from nerfpipe.scenes.writer import write_procedural_scene
    out = base / ("dynamic" if dynamic else "static")
    write_procedural_scene(out, dynamic=dynamic, resolution=24, n_train=30 if dynamic else 24, n_val=2,
                           n_test=3 if dynamic else 2, seed=int(dynamic), supersample=1, progress=False)
    return out


@pytest.fixture(scope="session")
def tiny_static_scene(tmp_path_factory) -> Path:
    return _tiny_scene(tmp_path_factory.mktemp("scenes"), dynamic=False)


@pytest.fixture(scope="session")
def tiny_dynamic_scene(tmp_path_factory) -> Path:
    return _tiny_scene(tmp_path_factory.mktemp("scenes"), dynamic=True)


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory, worker_id):
    """The whole pipeline on tiny params, run once per session and committed. The end-to-end tests copy it
    (``tests.pipeline_utils.copy_run``) instead of each running the pipeline from nothing: every stage costs a few
    seconds of Python and torch start-up, whatever its params. Under xdist the first worker that needs it builds it
    in the session's shared temporary folder and the others wait for it (the tests only copy it)."""
    if worker_id == "master":
        return _build_tiny_run(tmp_path_factory.mktemp("tiny_run"))
    from filelock import FileLock
    shared = tmp_path_factory.getbasetemp().parent           # one folder per session, common to its workers
    with FileLock(shared / "tiny_run.lock"):
        built = shared / "tiny_run" / "stdout.txt"
        if built.is_file():
            from tests.pipeline_utils import TinyRun
            return TinyRun(shared / "tiny_run" / "repo", built.read_text())
        shutil.rmtree(shared / "tiny_run", ignore_errors=True)       # a build that failed part-way
        run = _build_tiny_run(shared / "tiny_run")
        built.write_text(run.stdout)                                 # written last: the run is complete
        return run


def _build_tiny_run(base: Path):
    from tests.pipeline_utils import TinyRun, copy_repo, dvc, edit_params, git_commit, tiny_run_params
    repo = copy_repo(base / "repo")
    edit_params(repo, tiny_run_params)
    # every stage process records the files it opens (tests/audit/sitecustomize.py, tests/test_undeclared_files.py)
    audit = {"NERFPIPE_AUDIT_DIR": str(base / "audit"), "PYTHONPATH": str(REPO / "tests" / "audit")}
    out = dvc(repo, "repro", env=audit).stdout
    git_commit(repo, "tiny run")
    return TinyRun(repo, out)

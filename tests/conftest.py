from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# ../shared/datasets beside the checkout (CI has it too); NERFPIPE_SHARED overrides.
SHARED_DATASETS = Path(os.environ.get("NERFPIPE_SHARED", REPO.parent / "shared")) / "datasets"


@pytest.fixture
def shared_datasets() -> Path:
    if not SHARED_DATASETS.is_dir():
        pytest.skip(f"real datasets not found at {SHARED_DATASETS} (set NERFPIPE_SHARED to the folder holding datasets/)")
    return SHARED_DATASETS


@pytest.fixture(scope="session")
def tiny_static_scene(tmp_path_factory) -> Path:
    from nerfpipe.scenes.writer import write_procedural_scene
    out = tmp_path_factory.mktemp("scenes") / "static"
    write_procedural_scene(out, dynamic=False, resolution=24, n_train=24, n_val=2, n_test=2, seed=0,
                           supersample=1, progress=False)
    return out


@pytest.fixture(scope="session")
def tiny_dynamic_scene(tmp_path_factory) -> Path:
    from nerfpipe.scenes.writer import write_procedural_scene
    out = tmp_path_factory.mktemp("scenes") / "dynamic"
    write_procedural_scene(out, dynamic=True, resolution=24, n_train=30, n_val=2, n_test=3, seed=1,
                           supersample=1, progress=False)
    return out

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

"""Run the pipeline's own stages in a throw-away copy of the repo with edited params (the benchmarks that answer a
question through params only: bench.real_data, bench.fast_samplers, bench.right_size)."""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Callable

import yaml

from nerfpipe.pipeline.workspace import copy_workspace

REPO = Path(__file__).resolve().parents[1]


def prepare(workdir: str | None, prefix: str, edit: Callable[[dict], None]) -> Path:
    """A copy of the repo in ``workdir`` (or a temporary folder) whose params.yaml ``edit`` changed in place."""
    work = Path(workdir or tempfile.mkdtemp(prefix=f"nerfpipe_{prefix}_")) / "repo"
    copy_workspace(REPO, work)
    params = yaml.safe_load((work / "params.yaml").read_text())
    edit(params)
    (work / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    return work


def set_key(params: dict, key: str, value, merge: bool = False) -> None:
    """Set the dotted ``key`` of ``params`` to ``value``; ``merge``: a mapping updates the section key by key."""
    *parents, leaf = key.split(".")
    node = params
    for part in parents:
        node = node[part]
    merge = merge and isinstance(value, dict) and isinstance(node.get(leaf), dict)
    node[leaf] = {**node[leaf], **value} if merge else value


def repro(work: Path, *targets: str) -> None:
    """``check_params`` (it names a bad key before DVC's own parsing can fail on it), then ``dvc repro targets``."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "PYTHONPATH": str(work), "DVC_NO_ANALYTICS": "1"}
    subprocess.run([sys.executable, "-m", "stages.check_params"], cwd=work, env=env, check=True)
    subprocess.run([sys.executable, "-m", "dvc", "repro", *targets], cwd=work, env=env, check=True)

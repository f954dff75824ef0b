"""A throw-away copy of a nerfpipe checkout (what a fresh clone has, without generated outputs), for running the
real dvc.yaml with other params: the end-to-end tests and the real-data runs use it. Like a clone, it is a git
repo with one commit (DVCLive, and `dvc exp`, need a commit to stand on)."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from nerfpipe.pipeline import paths

GENERATED = {".git", ".venv", *(str(p) for p in (paths.DATA, paths.RUNS, paths.LOGS, paths.CHECKPOINT_ROOT, paths.METRICS,
                                                paths.REPORTS)), ".pytest_cache",
             "__pycache__"}


PROFILES = Path("profiles")                    # a folder per profile: its own params.yaml, dvc.yaml and outputs


def _skip(folder: str, names: list[str]) -> set[str]:
    """What a copy leaves out of ``folder``: caches."""
    return {n for n in names if n in ("__pycache__", "tmp", "cache")}


def copy_workspace(src: str | Path, dest: str | Path) -> Path:
    """Copy ``src`` to ``dest`` without generated folders, ``dvc.lock`` or the profiles (``profiles/``: other
    pipelines), and make it a fresh git repo."""
    src, dest = Path(src), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    for item in src.iterdir():
        # the copy runs the root pipeline: other profiles' stages would show in its `dvc status` with no lock
        if item.name in GENERATED or item.name == PROFILES.name or item.name.endswith(".egg-info"):
            continue
        if item.is_dir():
            shutil.copytree(item, dest / item.name, ignore=_skip)
        else:
            shutil.copy2(item, dest / item.name)
    (dest / "dvc.lock").unlink(missing_ok=True)
    git = lambda *a: subprocess.run(["git", "-c", "user.name=nerfpipe", "-c", "user.email=nerfpipe@localhost", *a],
                                    cwd=dest, check=True, capture_output=True)
    git("init", "-q")
    git("add", "-A")
    git("commit", "-q", "-m", "workspace copy")
    return dest

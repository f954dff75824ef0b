"""Resume checkpoints of training runs: written atomically every few steps into a scratch folder, resumed only
by the run they belong to, and never trusted blindly.

The scratch folder (``checkpoints/<stage>/<run>/`` in the stages) is not a DVC output: DVC deletes a stage's
outputs before it reruns the stage unless they are ``persist: true``, and it never run-caches a stage with a
persist output. So the checkpoint lives beside the outputs (git- and DVC-ignored) and is deleted once the stage
has written them. ``checkpoint.pt`` is the latest, ``checkpoint.prev.pt`` the one before: a truncated or garbage
latest file is reported by name and the previous one is used (or training restarts from scratch). A save never
leaves a moment without a loadable latest file: the new one is written and fsynced under a temporary name, the
current latest is hard-linked as the previous, and only then does the new file take the latest's name.
"""
from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

import torch

from nerfpipe.core.files import atomic_torch_save, fsynced_torch_save

LATEST, PREVIOUS = "checkpoint.pt", "checkpoint.prev.pt"


class ResumeStore:
    """Checkpoints of one run in ``folder``; ``fingerprint`` identifies the run (params, data and code)."""

    def __init__(self, folder: str | Path, fingerprint: str, log=print):
        self.folder, self.fingerprint, self.log = Path(folder), fingerprint, log

    @property
    def latest(self) -> Path:
        return self.folder / LATEST

    @property
    def previous(self) -> Path:
        return self.folder / PREVIOUS

    def _read(self, path: Path) -> dict | None:
        if not path.is_file():
            return None
        try:
            state = torch.load(path, map_location="cpu", weights_only=False)
        except Exception as exc:  # truncated zip, garbage bytes, foreign pickle
            self.log(f"checkpoint {path} is unreadable ({type(exc).__name__}: {exc}); not resuming from it")
            return None
        if not isinstance(state, dict) or not isinstance(state.get("step"), int) or "fingerprint" not in state:
            self.log(f"checkpoint {path} is not a nerfpipe checkpoint; not resuming from it")
            return None
        if state["fingerprint"] != self.fingerprint:
            self.log(f"checkpoint {path} belongs to other params, data or code; starting from scratch")
            return None
        return state

    def load(self) -> dict | None:
        """The newest good checkpoint of this run, or None."""
        for path in (self.latest, self.previous):
            state = self._read(path)
            if state is not None:
                return state
        return None

    def save(self, state: dict) -> None:
        """Write the new latest beside the old one, keep the old one as the previous, then rename the new one over
        the latest: a kill at any instant leaves a loadable ``checkpoint.pt`` (the old or the new)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        state = {**state, "fingerprint": self.fingerprint}
        if not self.latest.is_file():
            atomic_torch_save(state, self.latest)
            return
        tmp = fsynced_torch_save(state, self.folder)
        try:
            self._keep_as_previous()
            os.replace(tmp, self.latest)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise

    def _keep_as_previous(self) -> None:
        """The current latest becomes the previous too (a hard link, so the latest stays in place; a copy where the
        file system has no links)."""
        link = self.folder / f".{PREVIOUS}.link"
        with contextlib.suppress(FileNotFoundError):
            link.unlink()
        try:
            os.link(self.latest, link)
        except OSError:
            shutil.copy2(self.latest, link)
        os.replace(link, self.previous)

    def clear(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

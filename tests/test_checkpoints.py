"""Resume checkpoints survive a kill at any instant of a save: the child process below saves step 1, then dies
(``os._exit``, no clean-up) at one point of the save of step 2; ``checkpoint.pt`` must exist and load after each."""
from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
import torch

from nerfpipe.training.checkpoints import LATEST, PREVIOUS, ResumeStore

CHILD = textwrap.dedent("""
    import os, sys
    import torch
    from nerfpipe.training.checkpoints import ResumeStore
    folder, kill_at = sys.argv[1], int(sys.argv[2])
    store = ResumeStore(folder, "run-a")
    store.save({"step": 1, "weights": torch.arange(4.0)})
    calls = {"n": 0}
    def dying(real, partial_write=False):
        def wrapper(*args, **kwargs):
            calls["n"] += 1
            if calls["n"] == kill_at:
                if partial_write:       # killed in the middle of writing the file
                    args[1].write(b"PK\\x03\\x04 half a zip")
                    args[1].flush()
                os._exit(9)
            return real(*args, **kwargs)
        return wrapper
    torch.save = dying(torch.save, partial_write=True)
    os.link = dying(os.link)
    os.replace = dying(os.replace)
    store.save({"step": 2, "weights": torch.arange(4.0) * 2})
    print("saved", calls["n"])
""")


def _run_child(folder, kill_at: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CHILD, str(folder), str(kill_at)], capture_output=True, text=True,
                          timeout=120)


def test_a_save_goes_through_four_filesystem_steps(tmp_path):
    done = _run_child(tmp_path, kill_at=0)          # never killed
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["saved", "4"]    # torch.save, os.link + os.replace (the previous), os.replace
    store = ResumeStore(tmp_path, "run-a")
    assert store.load()["step"] == 2
    assert torch.load(tmp_path / PREVIOUS, weights_only=False)["step"] == 1


@pytest.mark.parametrize("kill_at", [1, 2, 3, 4])
def test_a_kill_inside_a_save_leaves_a_loadable_latest_checkpoint(tmp_path, kill_at):
    killed = _run_child(tmp_path, kill_at)
    assert killed.returncode == 9, killed.stderr
    latest = tmp_path / LATEST
    assert latest.is_file(), f"no {LATEST} after a kill at filesystem step {kill_at} of the save"
    assert torch.load(latest, weights_only=False)["step"] in (1, 2)
    logged = []
    state = ResumeStore(tmp_path, "run-a", log=logged.append).load()
    assert state is not None and state["step"] in (1, 2) and not logged
    assert torch.equal(state["weights"], torch.arange(4.0) * state["step"])

"""Beyond one machine: outputs restored from a shared DVC remote and its run-cache (also for a params value this
clone's dvc.lock does not hold), queued experiments over a sampler knob, and stages that import the nerfpipe of the
workspace they run in (so an experiment that changes code runs that code)."""
import json
import subprocess
import sys

import pandas as pd
import pytest

from nerfpipe.pipeline.sweeps import experiment_rows, load_sweep
from tests.pipeline_utils import copy_repo, copy_run, dvc, edit_params, env_for, git_commit, ran_stages

pytestmark = pytest.mark.slow


def _git(repo, *args):
    return subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, text=True)


def _metrics(repo):
    shown = json.loads(dvc(repo, "metrics", "show", "--json").stdout)
    return {path: data for rev in shown.values() for path, data in rev.get("data", {}).items()}


def test_run_cache_through_a_local_remote(tmp_path, tiny_run):
    assert "pretrain@tnerf-0" in ran_stages(tiny_run.stdout)
    a = copy_run(tiny_run, tmp_path / "a")
    dvc(a, "remote", "add", "-d", "shared", str(tmp_path / "remote"))
    git_commit(a, "a remote")
    dvc(a, "push", "--run-cache")
    # a second value of a knob, run and pushed to the run-cache, but not committed
    edit_params(a, lambda p: p["pretrain"]["train"].update(lr=2e-3))
    dvc(a, "repro", "eval_pretrain")
    dvc(a, "push", "--run-cache")

    b = tmp_path / "b"
    subprocess.run(["git", "clone", "-q", str(a), str(b)], check=True)
    # the whole run-cache, and the objects of the clone's dvc.lock
    dvc(b, "pull", "--run-cache")
    again = dvc(b, "repro", "eval_pretrain")
    assert ran_stages(again.stdout) == [] and "Data and pipelines are up to date" in again.stdout
    assert _metrics(b) == _metrics_at_head(a, tmp_path)
    # the clone's dvc.lock knows lr 4e-3; lr 2e-3 ran elsewhere: its training comes back from the run-cache
    edit_params(b, lambda p: p["pretrain"]["train"].update(lr=2e-3))
    # `--pull`: the run-cache entry names outputs that this clone's cache lacks; DVC fetches them from the remote
    restored = dvc(b, "repro", "--pull", "eval_pretrain")
    assert "Stage 'pretrain@tnerf-0' is cached - skipping run, checking out outputs" in restored.stdout
    assert "pretrain@tnerf-0" not in ran_stages(restored.stdout)
    assert (b / "runs/pretrain/tnerf-0/model.pt").is_file()


def _metrics_at_head(repo, tmp_path):
    """The metrics the committed revision of ``repo`` reports (its workspace has moved on)."""
    shown = json.loads(dvc(repo, "metrics", "show", "--json", "-a").stdout)
    head = _git(repo, "rev-parse", "HEAD").stdout.strip()
    rev = shown.get(head) or shown.get("HEAD") or next(v for k, v in shown.items() if k != "workspace")
    return rev["data"]


def test_a_named_sweep_runs_as_queued_experiments_and_travels_by_exp_push_and_pull(tmp_path, tiny_run):
    origin = tmp_path / "origin.git"
    subprocess.run(["git", "init", "-q", "--bare", str(origin)], check=True)
    repo = copy_run(tiny_run, tmp_path / "repo")                 # the baseline: the whole tiny pipeline, committed
    (repo / "sweeps.yaml").write_text("tiny_mix:\n  target: eval_finetune\n  set: ['finetune.delta.mix=0.2,0.8']\n")
    dvc(repo, "remote", "add", "-d", "shared", str(tmp_path / "remote"))
    git_commit(repo, "a sweep and a remote")
    _git(repo, "remote", "add", "origin", str(origin))
    _git(repo, "push", "-q", "origin", "HEAD:refs/heads/main")
    dvc(repo, "push")

    proc = subprocess.run([sys.executable, "-m", "nerfpipe.pipeline.sweeps", "tiny_mix", "--jobs", "1"], cwd=repo,
                          env=env_for(repo), capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "sweep tiny_mix: 2 experiments with -j 1" in proc.stdout
    table = pd.read_csv(repo / "reports/tables/sweep_tiny_mix.csv")
    assert table["finetune.delta.mix"].tolist() == [0.2, 0.8]
    assert table["tnerf-delta.psnr"].nunique() == 2            # the knob reached the runs
    shown = json.loads(dvc(repo, "exp", "show", "--json").stdout)
    assert experiment_rows(shown, load_sweep("tiny_mix", repo / "sweeps.yaml")).shape[0] == 2

    # another machine: its clone of the git remote gathers the experiments and their outputs
    names = table["experiment"].tolist()
    dvc(repo, "exp", "push", "origin", *names)
    other = tmp_path / "other"
    subprocess.run(["git", "clone", "-q", "-b", "main", str(origin), str(other)], check=True)
    dvc(other, "exp", "pull", "origin", *names)
    there = experiment_rows(json.loads(dvc(other, "exp", "show", "--json").stdout),
                            load_sweep("tiny_mix", repo / "sweeps.yaml"))
    assert sorted(there["tnerf-delta.psnr"]) == pytest.approx(sorted(table["tnerf-delta.psnr"]), abs=1e-4)  # table: 4 dp
    # a branch of the experiment and a pull get its files there (the experiment ran eval_finetune's chain only:
    # --allow-missing passes over outputs of the baseline that were never pushed from the experiment)
    dvc(other, "exp", "branch", names[1], "swept")
    _git(other, "checkout", "-q", "swept")
    dvc(other, "pull", "--allow-missing")
    assert json.loads((other / "metrics/finetune/tnerf-delta-from0-0.json").read_text())["psnr"] == pytest.approx(
        table["tnerf-delta.psnr"].iloc[1], abs=1e-4)
    assert (other / "runs/finetune/tnerf-delta-from0-0/model.pt").is_file()      # outputs came from the DVC remote


def test_stages_import_the_workspace_nerfpipe(tmp_path):
    repo = copy_repo(tmp_path / "repo")
    init = repo / "nerfpipe" / "__init__.py"
    init.write_text(init.read_text() + '\nprint("nerfpipe imported from", __file__)\n')
    out = dvc(repo, "repro", "check_params").stdout
    assert f"nerfpipe imported from {repo / 'nerfpipe' / '__init__.py'}" in out

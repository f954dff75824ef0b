"""One module owns every output path: each out, metric and plot that dvc.yaml declares is a path that
nerfpipe/pipeline/paths.py makes (a constant, or a function of names), and each path it makes is declared."""
from __future__ import annotations

from fnmatch import fnmatch

from nerfpipe.pipeline import paths
from tests.conftest import REPO
from tests.dvc_checks import stage_outputs

# every path of the paths module, with "*" for the names a stage fills in
PATTERNS = {
    "PARAMS_OK": str(paths.PARAMS_OK), "IMAGE_DIR": str(paths.IMAGE_DIR), "scene_dir": str(paths.scene_dir("*")),
    "RunLayout.out": str(paths.RunLayout("*", "*").out),
    "RunLayout.logs": str(paths.RunLayout("*", "*").logs), "CHOICE_DIR": str(paths.CHOICE_DIR),
    "weightmap_dir": str(paths.weightmap_dir("*", "*")), "metrics_file": str(paths.metrics_file("*", "*")),
    "metrics group": str(paths.metrics_file("*", "*").parent), "table_file": str(paths.table_file("*")),
    "figure_dir": str(paths.figure_dir("*")), "figure": str(paths.figure_dir("*") / "*.png"),
    "scenes figure": str(paths.FIGURES / "scenes.png"), "REPORT": str(paths.REPORT),
}


def test_every_declared_output_is_a_path_of_the_paths_module():
    declared = stage_outputs(REPO)
    assert declared, "no outputs found in dvc.yaml"
    orphans = [f"{stage}: {out}" for stage, out in declared if not any(fnmatch(out, p) for p in PATTERNS.values())]
    assert orphans == []


def test_every_path_of_the_paths_module_is_declared():
    outs = [out for _, out in stage_outputs(REPO)]
    unused = [name for name, pattern in PATTERNS.items() if not any(fnmatch(out, pattern) for out in outs)]
    assert unused == []


def test_an_output_typed_by_hand_is_caught():
    assert any(fnmatch("runs/train_static/nerf5d-0", p) for p in PATTERNS.values())
    assert not any(fnmatch("results/static.csv", p) for p in PATTERNS.values())

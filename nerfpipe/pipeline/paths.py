"""Every path the pipeline writes, in one module: dvc.yaml's outs are these (tests/test_paths.py checks both ways),
and no other module names an output folder. All paths are relative to the workspace (a clone, or the temporary
copy a queued DVC experiment runs in)."""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

DATA = Path("data")
PARAMS_OK = DATA / "params.ok"                 # check_params: every section checked (every stage depends on it)
IMAGE_DIR = DATA / "image"                     # prepare_image: the 2D fit's image
IMAGE = IMAGE_DIR / "image.png"
IMAGE_INFO = IMAGE_DIR / "info.json"
SCENES = DATA / "scenes"                       # make_scene: a rendered scene, or a pointer to real data
SCENE_INFO = "scene_info.json"

RUNS = Path("runs")                            # cached outputs of training stages
LOGS = Path("logs")                            # their DVCLive step logs (plotted by `dvc plots`)
CHECKPOINT_ROOT = Path("checkpoints")          # resume checkpoints of unfinished runs (ignored scratch)
CHOICE_DIR = RUNS / "capacity"                 # the capacity choice per group and the member files
WEIGHTMAPS = RUNS / "weightmaps"               # the guided samplers' maps, one folder per kind and seed

METRICS = Path("metrics")                      # git-tracked JSON, one file per run (`dvc metrics show`)
REPORTS = Path("reports")
TABLES = REPORTS / "tables"
FIGURES = REPORTS / "figures"
REPORT = REPORTS / "report.md"


def scene_dir(group: str) -> Path:
    """The scene folder of a training group (``static`` or ``dynamic``)."""
    return SCENES / group


def metrics_file(group: str, run: str) -> Path:
    return METRICS / group / f"{run}.json"


def table_file(name: str) -> Path:
    return TABLES / f"{name}.csv"


def figure_dir(group: str) -> Path:
    return FIGURES / group


def weightmap_dir(kind: str, seed: int) -> Path:
    return WEIGHTMAPS / f"{kind}-{seed}"


def run_name(name: str, seed: int) -> str:
    """The folder / metrics name of one run: ``<member>-<seed>`` (member names hold no '-')."""
    return f"{name}-{seed}"


def finetune_name(model: str, sampler: str, start_seed: int, seed: int) -> str:
    """The run name of a fine-tuning run: ``<model>-<sampler>-from<start_seed>-<seed>`` (it continues the pretrained
    run ``<model>-<start_seed>`` with its own ``seed``)."""
    return f"{model}-{sampler}-from{start_seed}-{seed}"


@dataclass(frozen=True)
class RunLayout:
    """The files of run ``run`` of training stage ``stage``."""
    stage: str
    run: str

    @classmethod
    def of(cls, stage: str, name: str, seed: int) -> "RunLayout":
        return cls(stage, run_name(name, seed))

    @property
    def out(self) -> Path:           # model.pt, summary.json (a DVC output)
        return RUNS / self.stage / self.run

    @property
    def logs(self) -> Path:          # DVCLive logs (a DVC output, plotted by dvc plots)
        return LOGS / self.stage / self.run

    @property
    def resume(self) -> Path:        # resume checkpoints (ignored scratch; deleted when the run has finished)
        return CHECKPOINT_ROOT / self.stage / self.run

    def drop_resume(self) -> None:
        """Delete the resume checkpoints once the outputs are written (and empty parents of the scratch folder)."""
        shutil.rmtree(self.resume, ignore_errors=True)
        for parent in (self.resume.parent, CHECKPOINT_ROOT):
            if parent.is_dir() and not any(parent.iterdir()):
                parent.rmdir()

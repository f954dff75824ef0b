"""The fine-tuning stages as the pipeline runs them (report Secs. 5-6): run ``<model>-<sampler>-from<start>-<seed>``
continues the pretrained run ``<model>-<start>`` (``start`` one of ``finetune.start_seeds``) with a pixel sampler of
the registry and its own seed, reading the weight map of that start that its sampler draws from, and writes its
model at every evaluation step and its logs; ``eval_finetune`` scores them. The runs of a comparison that share a
start begin from the same weights, as the report's did; their seeds vary what fine-tuning draws, the starts what
pretraining did."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nerfpipe.config.finetune import FinetuneTrainConfig, MSEMapConfig
from nerfpipe.config.scenes import SceneLoadConfig
from nerfpipe.core.files import write_json
from nerfpipe.core.provenance import running_code_digest
from nerfpipe.core.runtime import pick_device
from nerfpipe.data.from_config import load_split
from nerfpipe.data.models import FINETUNE_FILE
from nerfpipe.guided.finetune import finetune_run, run_record
from nerfpipe.nerf.pixel_samplers import SAMPLERS
from nerfpipe.pipeline import paths
from nerfpipe.pipeline.paths import RunLayout, finetune_name

DYNAMIC = "dynamic"     # fine-tuning continues the dynamic group's pretrained runs


@dataclass(frozen=True)
class FinetuneRun:
    """What a fine-tuning stage reads: the sampler and its knobs (its registry entry's dataclass), the shared
    training knobs, the absolute evaluation steps, the training frames' loading and (MSE refreshes) the map's."""
    sampler: str
    knobs: object
    train: FinetuneTrainConfig
    steps: tuple[int, ...]
    data: SceneLoadConfig
    mse_map: MSEMapConfig | None
    start_seed: int                 # the pretrained run (and its weight maps) this fine-tuning run continues


def finetune_member(model: str, seed: int, cfg: FinetuneRun) -> dict:
    """Fine-tune the pretrained ``model`` of ``cfg.start_seed`` with ``cfg.sampler`` and ``seed``; returns what it
    wrote to ``runs/finetune/<run>/finetune.json``."""
    layout = RunLayout("finetune", finetune_name(model, cfg.sampler, cfg.start_seed, seed))
    scene = paths.scene_dir(DYNAMIC)
    train = load_split(cfg.data, scene, "train", dynamic=True)
    val = load_split(cfg.data, scene, "val", dynamic=True, max_frames=1)
    kind = SAMPLERS[cfg.sampler]
    maps = {}
    if kind.weight_map is not None:     # its arrays only: the map's info.json (timings) is eval_finetune's to read
        folder = paths.weightmap_dir(kind.weight_map, cfg.start_seed)
        maps = {name: np.load(folder / f"{name}.npy") for name in kind.arrays}
    summary, clocks = finetune_run(
        RunLayout.of("pretrain", model, cfg.start_seed).out, cfg.sampler, cfg.train, cfg.steps, train, val,
        layout.out, seed=seed, device=pick_device(), knobs=cfg.knobs, maps=maps, mse_map=cfg.mse_map,
        log_dir=layout.logs, resume_dir=layout.resume, code_version=running_code_digest())
    record = run_record(model, cfg.sampler, seed, cfg.start_seed, summary, clocks)
    write_json(record, layout.out / FINETUNE_FILE)
    layout.drop_resume()
    print(f"finetune {layout.run}: {summary.train_seconds:.1f} s, snapshots at steps {list(clocks)}")
    return record

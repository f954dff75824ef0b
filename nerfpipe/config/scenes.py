"""Configs of the scene data: ``data.static`` / ``data.dynamic`` (what to render or where real data lie) and the
part of them that loading for training or evaluation reads."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from nerfpipe.core.params import ConfigError, spec

PROCEDURAL = "procedural"
SceneTestSplit = Literal["test", "val"]


def _check_scene_source(source: str, key_path: str) -> None:
    """A real source must be an existing scene folder (read in place); checked before any rendering."""
    if source == PROCEDURAL:
        return
    root = Path(source)
    if not root.is_dir():
        raise ConfigError(f"{key_path}: got {source!r}, but {root.resolve()} is not a folder; "
                          f"allowed: {PROCEDURAL!r} or the path of a Blender/D-NeRF scene folder")
    if not (root / "transforms_train.json").is_file():
        raise ConfigError(f"{key_path}: got {source!r}, but {root.resolve()} has no transforms_train.json; "
                          f"allowed: {PROCEDURAL!r} or the path of a Blender/D-NeRF scene folder")


@dataclass(frozen=True)
class StaticSceneConfig:
    source: str = PROCEDURAL                  # or a real scene folder, e.g. ../shared/datasets/nerf_synthetic/lego
    resolution: int = spec(100, lo=8, hi=800)  # render size (procedural) and load size for training
    n_train: int = spec(100, lo=1, hi=1000)   # counts apply to procedural rendering only
    n_val: int = spec(8, lo=1, hi=1000)
    n_test: int = spec(8, lo=1, hi=1000)
    seed: int = spec(0, lo=0)
    supersample: int = spec(2, lo=1, hi=8)    # s x s samples per pixel, averaged in premultiplied alpha
    test_split: SceneTestSplit = "test"       # file split read as "test" ("val" for the D-NeRF lego)
    white_background: bool = True
    camera_radius: float = spec(4.0, lo=1.5, hi=20.0)    # procedural: cameras on a sphere of this radius (Blender's 4)
    arm: Literal["thin", "bucket"] = "thin"              # procedural: the excavator's arm (nerfpipe.scenes.scene)

    def validate(self, path: str) -> None:
        _check_scene_source(self.source, f"{path}.source")

    def procedural_kwargs(self) -> dict:
        """The procedural writer's scene knobs."""
        return {"camera_radius": self.camera_radius, "arm": self.arm}


@dataclass(frozen=True)
class DynamicSceneConfig(StaticSceneConfig):
    """As the static scene; procedural train times run 0.0 ... 1.0 evenly, val/test times fall between them; the arm
    moves by ``motion`` (``sine``: a swing and back, ``cycles`` times; ``ramp``: raised steadily by
    ``amplitude_deg`` over the sequence)."""
    n_train: int = spec(100, lo=2, hi=1000)
    n_test: int = spec(10, lo=1, hi=1000)
    seed: int = spec(1, lo=0)
    motion: Literal["sine", "ramp"] = "sine"
    amplitude_deg: float = spec(30.0, lo=0.0, hi=180.0)
    cycles: float = spec(1.0, lo=0.0, lo_open=True, hi=20.0)

    def procedural_kwargs(self) -> dict:
        return {**super().procedural_kwargs(),
                "motion": {"profile": self.motion, "amplitude_deg": self.amplitude_deg, "cycles": self.cycles}}


@dataclass(frozen=True)
class SceneLoadConfig:
    """What loading a scene for training or evaluation reads of ``data.static`` / ``data.dynamic``."""
    resolution: int = spec(100, lo=8, hi=800)
    white_background: bool = True
    test_split: SceneTestSplit | None = None   # evaluation only: which file split is "test"


TRAIN_LOAD_KEYS = ("resolution", "white_background")
EVAL_LOAD_KEYS = ("resolution", "white_background", "test_split")


SCENE_CONFIGS = {"static": StaticSceneConfig, "dynamic": DynamicSceneConfig}    # data.<group>

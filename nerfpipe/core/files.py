"""Files that a kill never leaves half-written: atomic writes (temporary file, fsync, rename), JSON that every JSON
reader accepts, torch.save through the same path."""
from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np


def _atomic_replace(path: Path, write) -> None:
    """Write to a temporary file in the same folder, fsync, rename: a kill leaves the old file or the new one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(data: bytes, path: str | Path) -> None:
    _atomic_replace(Path(path), lambda fh: fh.write(data))


def fsynced_torch_save(obj: Any, folder: str | Path) -> Path:
    """torch.save into a new temporary file in ``folder``, fsynced; the caller renames it into place."""
    import torch
    fd, tmp = tempfile.mkstemp(prefix=".save.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            torch.save(obj, fh)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return Path(tmp)


def atomic_torch_save(obj: Any, path: str | Path) -> None:
    """torch.save through a temporary file and a rename: a kill never leaves a half-written file."""
    import torch
    _atomic_replace(Path(path), lambda fh: torch.save(obj, fh))


def json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _finite_or_none(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    return obj


def json_text(obj: Any) -> str:
    """Pretty JSON; NaN/inf become null so every JSON reader (and dvc metrics) accepts it."""
    return json.dumps(_finite_or_none(obj), indent=2, sort_keys=False, default=json_default) + "\n"


def write_json(obj: Any, path: str | Path) -> None:
    atomic_write_bytes(json_text(obj).encode(), path)


def read_json(path: str | Path) -> Any:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: not found (did the stage that writes it run?)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: not valid JSON: {exc}") from exc

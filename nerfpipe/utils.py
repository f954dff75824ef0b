"""Small shared helpers: atomic file writes, JSON, hashing of configs and arrays, timing, progress, memory."""
from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import resource
import sys
import tempfile
import time
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import Any, Iterator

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


def atomic_torch_save(obj: Any, path: str | Path) -> None:
    """torch.save through a temporary file and a rename: a kill never leaves a half-written file."""
    import torch
    _atomic_replace(Path(path), lambda fh: torch.save(obj, fh))


def _json_default(x):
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
    return json.dumps(_finite_or_none(obj), indent=2, sort_keys=False, default=_json_default) + "\n"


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


def fingerprint(*parts) -> str:
    """A stable hash of configs and plain values (dataclasses become dicts)."""
    blob = json.dumps([asdict(p) if is_dataclass(p) else p for p in parts], sort_keys=True, default=_json_default)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def array_digest(*arrays) -> str:
    """sha256 of the bytes, shapes and dtypes of numpy arrays (None allowed): a content hash of training data."""
    h = hashlib.sha256()
    for a in arrays:
        if a is None:
            h.update(b"none")
            continue
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


@contextlib.contextmanager
def timer() -> Iterator[dict]:
    """``with timer() as t: ...`` then ``t['seconds']``."""
    out = {"seconds": math.nan}
    start = time.perf_counter()
    try:
        yield out
    finally:
        out["seconds"] = time.perf_counter() - start


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MiB (Linux reports KiB, macOS bytes)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024


def progress_bar(total: int | None = None, desc: str = "", *, enabled: bool = True, **kwargs):
    """A tqdm bar; in logs (no terminal) it updates every 10 s instead of flooding the file."""
    from tqdm import tqdm
    interactive = sys.stderr.isatty()
    return tqdm(total=total, desc=desc, disable=not enabled, mininterval=0.2 if interactive else 10.0,
                dynamic_ncols=interactive, **kwargs)

"""What a run measures of itself: wall time, peak memory, and a progress bar that does not flood a log."""
from __future__ import annotations

import contextlib
import math
import resource
import sys
import time
from typing import Iterator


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

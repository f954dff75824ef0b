"""Stable content hashes: of configs and plain values (resume fingerprints), and of training arrays."""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, is_dataclass

import numpy as np

from nerfpipe.core.files import json_default


def fingerprint(*parts) -> str:
    """A stable hash of configs and plain values (dataclasses become dicts)."""
    blob = json.dumps([asdict(p) if is_dataclass(p) else p for p in parts], sort_keys=True, default=json_default)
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

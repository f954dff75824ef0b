"""nerfpipe: a reproducible DVC pipeline for a NeRF research report.

Importing nerfpipe before torch fixes MKL/OpenMP to a static thread team and MKL to one code path (see
:mod:`nerfpipe.core.env`), and gives oneDNN room for the kernels of every padded batch size
(:mod:`nerfpipe.nerf.render.batching`). MKL reads these when torch loads it, so they are set here; a value already in
the environment wins (``MKL_CBWR=AUTO`` gives back MKL's own choice of path)."""
import os as _os

from nerfpipe.core.env import REPRODUCIBLE_ENV as _REPRODUCIBLE_ENV

for _key, _value in {**_REPRODUCIBLE_ENV, "ONEDNN_PRIMITIVE_CACHE_CAPACITY": "4096"}.items():
    _os.environ.setdefault(_key, _value)

__version__ = "0.2.0"

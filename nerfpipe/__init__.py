"""nerfpipe: a reproducible DVC pipeline for a NeRF research report.

Importing nerfpipe before torch fixes MKL/OpenMP to a static thread team (see :mod:`nerfpipe.runtime`) and gives
oneDNN room for the kernels of every padded batch size (:mod:`nerfpipe.render.batching`)."""
import os as _os

for _key, _value in (("MKL_DYNAMIC", "FALSE"), ("OMP_DYNAMIC", "FALSE"), ("ONEDNN_PRIMITIVE_CACHE_CAPACITY", "4096")):
    _os.environ.setdefault(_key, _value)

__version__ = "0.2.0"

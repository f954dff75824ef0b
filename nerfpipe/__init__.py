"""nerfpipe: a reproducible DVC pipeline for a NeRF research report."""
__version__ = "0.1.0"

"""Layer 1: images as float arrays in [0, 1] (8-bit PNG files, the 2D fit's source image) and image metrics
(:mod:`.metrics`, the metric registry). numpy / scikit-image / torchmetrics; imports only :mod:`nerfpipe.core`."""

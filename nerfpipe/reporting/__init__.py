"""Layer 6: figures (one style, :mod:`.style`) and the markdown report (:mod:`.report`, its sections and the
rendering of the seed report's claims). Reads results and renders trained models for figures; never trains, and
never imports :mod:`nerfpipe.pipeline` (the pipeline hands it the paths)."""

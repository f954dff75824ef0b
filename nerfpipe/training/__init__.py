"""Layer 4: the trainer engine: the NeRF training loop (:mod:`.trainer`), the state a run saves and resumes
(:mod:`.state`, shared with the 2D fit), resume checkpoints (:mod:`.checkpoints`) and step logs (:mod:`.logs`).
Knows nothing of the DVC layout (that is :mod:`nerfpipe.pipeline`)."""

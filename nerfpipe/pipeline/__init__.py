"""Layer 7, what knows the DVC layout: every output path (:mod:`.paths`), how a stage runs (:mod:`.cli`), the
members of the training stages and the capacity member files (:mod:`.members`), the evaluation of a training
group (:mod:`.evaluate`), sweeps of DVC experiments and workspace copies. Stages (``stages/``) call into it."""

"""Layer 0, imported by every other layer and importing none: errors a user can act on, the runtime (device,
threads, seeds, precision), files written atomically, hashes, measurements, provenance of the running code, and
the machinery that builds typed configs from ``params.yaml`` (:mod:`.params`)."""

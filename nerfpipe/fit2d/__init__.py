"""Layer 5, report Sec. 2: the 2D fit of one image by a coordinate MLP with positional encoding (:mod:`.fit`) and
its Table 1 (:mod:`.table`)."""

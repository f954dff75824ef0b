"""Layer 5, report Secs. 5-6: the weight maps that guide fine-tuning (:mod:`.weightmaps`) and guided fine-tuning
itself (:mod:`.finetune`)."""

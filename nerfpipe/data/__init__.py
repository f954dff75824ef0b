"""Layer 3: the files runs exchange: scene folders (:mod:`.loader`, loaded as the params say by
:mod:`.from_config`) and trained model files with their summaries and saved renders (:mod:`.models`). Imports core,
nerf, image and config."""

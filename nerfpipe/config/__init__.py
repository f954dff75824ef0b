"""The pipeline's typed, frozen configs, one module per stage family (:mod:`.scenes`, :mod:`.fit2d`, :mod:`.nerf`,
:mod:`.finetune`, :mod:`.report`), and the rules between sections (:mod:`.pipeline`). The machinery that builds
them from ``params.yaml`` is :mod:`nerfpipe.core.params`. This package re-exports nothing, so that editing one
family's config reruns only its stages."""

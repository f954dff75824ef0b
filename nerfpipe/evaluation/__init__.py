"""Layer 4: scores of trained runs (:mod:`.scoring`), tables of the spread over seeds (:mod:`.tables`), verdicts on
differences (:mod:`.verdicts`), the seed report's numbers and claims (:mod:`.reference`, :mod:`.claims`) and the
capacity choice. Never imports :mod:`nerfpipe.training`: evaluating a run needs only its model file."""

"""The one base class of errors a user can act on (a bad param, bad data, a run that diverged): stages print them
as one line instead of a traceback (:mod:`nerfpipe.pipeline.cli`)."""


class UserError(Exception):
    """An error whose message says what is wrong and what is allowed; no traceback needed."""

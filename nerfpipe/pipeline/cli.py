"""How every stage runs: parse its arguments, read params.yaml, build its configs (every check before any data is
read), fix the runtime, run it; a user error becomes one line on stderr and exit status 2.

Set ``NERFPIPE_DEBUG=1`` to see the traceback as well.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Callable, Mapping

from nerfpipe.core.errors import UserError
from nerfpipe.core.params import load_params

DEBUG_ENV = "NERFPIPE_DEBUG"
# Besides UserError (bad params, bad data): a diverged run and a missing input are said in one line too.
ONE_LINE_ERRORS = (UserError, FloatingPointError, FileNotFoundError)


def stage_main(parser: Callable[[], argparse.ArgumentParser], configure: Callable[[Mapping, Any], Any],
               run: Callable[[Any, Any], None], argv: list[str] | None = None) -> None:
    p = parser()
    p.prog = f"stage {Path(sys.argv[0]).stem}"
    p.add_argument("--params", default="params.yaml", help="the params file (default: params.yaml)")
    args = p.parse_args(argv)
    try:
        cfg = configure(load_params(args.params), args)
        from nerfpipe.core.runtime import configure_runtime
        configure_runtime()
        run(cfg, args)
    except ONE_LINE_ERRORS as exc:
        if os.environ.get(DEBUG_ENV):
            raise
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        print(f"(set {DEBUG_ENV}=1 for the traceback)", file=sys.stderr)
        raise SystemExit(2) from None

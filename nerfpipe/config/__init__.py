"""Typed, frozen configs built from ``params.yaml``: the machinery in :mod:`.core`, one module per stage family
(:mod:`.scenes`, :mod:`.fit2d`, :mod:`.nerf`, ...), so that editing one family's config reruns only its stages."""
from nerfpipe.config.core import (PARAMS_FILE, ConfigError, Precision, build, load_list, load_params, load_section,
                                  member_names, section, spec)

__all__ = ["PARAMS_FILE", "ConfigError", "Precision", "build", "load_list", "load_params", "load_section",
           "member_names", "section", "spec"]

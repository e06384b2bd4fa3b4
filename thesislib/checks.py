"""Deprecated: the shared argument checks are :mod:`thesislib.arguments` (renamed so that they are
not confused with :mod:`thesislib.projection.checks`); this alias goes in the next release."""

import warnings

from .arguments import *  # noqa: F401,F403
from .arguments import integer, number, number_list  # noqa: F401

warnings.warn("thesislib.checks is now thesislib.arguments", DeprecationWarning, stacklevel=2)

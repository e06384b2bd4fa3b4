"""Deprecated: the typed views of results files are :mod:`thesislib.typed_results` (renamed so that
they are not confused with the detector's scene records); this alias goes in the next release."""

import warnings

from .typed_results import *  # noqa: F401,F403
from .typed_results import (Record, StoredComparisons, comparisons, field, is_comparison,  # noqa: F401
                            mapping, number, numbers)

warnings.warn("thesislib.records is now thesislib.typed_results", DeprecationWarning, stacklevel=2)

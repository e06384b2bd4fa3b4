"""Deprecated alias of :mod:`thesislib.traffic.distance.report` (what notebook 06 reports from its
trained distance modules), kept for one release: import ``thesislib.traffic.distance.report``.
Its ``PRIMARY`` is now the thesis's own contrast, ``pixels_vs_no_pixel`` (issue 45: Table 4.2's Δ
judges D_d against D_d^no-pixel); D_d against the control is a claim of its own (``PRIMARIES``)."""

import warnings

from .distance.report import (ARM_PAIRS, PRIMARY, arm_comparisons, closest_target, level_key, mask_boxes,
                              noise_comparisons, test_scores, thesis_rows)

__all__ = ["ARM_PAIRS", "PRIMARY", "arm_comparisons", "closest_target", "level_key", "mask_boxes",
           "noise_comparisons", "test_scores", "thesis_rows"]

warnings.warn("thesislib.traffic.distance_report is deprecated; import thesislib.traffic.distance.report",
              DeprecationWarning, stacklevel=2)

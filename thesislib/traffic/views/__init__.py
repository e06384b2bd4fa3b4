"""Notebook 07 (beyond the thesis's Section 4.4): what a distance module's pixel branch sees of a
box (planar, turned pinhole, spherical or whole-frame views), the modules that see them, and what
the notebook reports.

Its modules:

- :mod:`thesislib.traffic.views.modules` -- Distance modules whose pixel branch sees the frame as a
  plane, as turned pinhole views or as a sphere (notebook 07), under cameras whose pose changes from
  frame to frame;
- :mod:`thesislib.traffic.views.report` -- What notebook 07 reports from its runs: test errors per
  arm and pose set, the generalisation gaps, their comparisons and the convergence checks;
- :mod:`thesislib.traffic.views.sampling` -- What a distance module's pixel branch sees of a box
  (notebook 07): resamplings of a frame.
"""

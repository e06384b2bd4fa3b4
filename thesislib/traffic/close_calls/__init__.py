"""Notebook 08 (beyond the thesis): from boxes to close calls, their anticipation, where they are,
and tracks of boxes across frames.

Its modules:

- :mod:`thesislib.traffic.close_calls.anticipation` -- Anticipating close calls on their onsets, and
  a learned predictor (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.close_calls.location` -- Where the close calls are, measured against a
  reference (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.close_calls.pipeline` -- From boxes to close calls: the pipeline of
  notebook 08 (beyond the thesis);
- :mod:`thesislib.traffic.close_calls.report` -- What notebook 08 reports: the events' scores, where
  the close calls are and their anticipation, with their intervals, and its tables;
- :mod:`thesislib.traffic.close_calls.tracking` -- Tracks of boxes across frames (beyond the thesis,
  notebook 08).
"""

"""Notebook 08 (beyond the thesis): from boxes to close calls, their anticipation, where they are,
and tracks of boxes across frames.

Its modules:

- :mod:`thesislib.traffic.close_calls.anticipation` -- Anticipating close calls on their onsets, and
  a learned predictor (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.close_calls.experiment` -- Notebook 08's experiment, step by step: the
  sequences of its three splits and their true close calls, the distance module of each run, and
  every estimator's series on every run and split;
- :mod:`thesislib.traffic.close_calls.figures` -- The figures of notebook 08: the plan with the true
  close calls, the maps of where they are, and the ROC curves of their anticipation;
- :mod:`thesislib.traffic.close_calls.location` -- Where the close calls are, measured against a
  reference (notebook 08, beyond the thesis);
- :mod:`thesislib.traffic.close_calls.pipeline` -- From boxes to close calls: the pipeline of
  notebook 08 (beyond the thesis);
- :mod:`thesislib.traffic.close_calls.report` -- What notebook 08 reports: the splits, the
  thresholds, the events' scores and comparisons, where the close calls are and their anticipation,
  with their intervals, and its tables;
- :mod:`thesislib.traffic.close_calls.tracking` -- Tracks of boxes across frames (beyond the thesis,
  notebook 08).
"""

"""What notebook 08 reports (``thesislib.traffic.close_calls.report``), against hand-made counts."""

import numpy as np
import pytest

from thesislib.traffic.close_calls import report
from thesislib.traffic.close_calls.pipeline import ESTIMATORS


def test_count_error_is_estimated_minus_true_per_hour_averaged_over_runs():
    # (tp, fp, fn) of two runs on two sequences of half an hour each
    counts = np.array([[[2, 3, 1], [0, 1, 0]], [[1, 0, 2], [0, 0, 0]]])
    per_hour = report.count_error_per_hour(counts, 0.5)
    # run 0: 6 estimated, 3 true, in 1 h: +3; run 1: 1 estimated, 3 true: -2
    assert per_hour([0, 1], [0, 1]) == pytest.approx(0.5)
    assert per_hour([0], [1]) == pytest.approx(2.0)  # one false positive in half an hour


def test_event_scores_count_the_runs_that_predict_nothing():
    silent = np.array([[[0, 0, 3]], [[2, 1, 1]]])
    scores = report.event_scores({"oracle": silent}, {"oracle": 1.0}, 2, 1.0)["oracle"]
    assert scores["runs_without_predictions"] == 1 and scores["threshold_s"] == 1.0
    assert scores["f1"] == pytest.approx((0 + 4 / 6) / 2)
    assert not np.isfinite(scores["precision"]["value"])  # undefined in the silent run
    assert "undefined (1 run(s) without predictions)" in report.event_rows(
        {"oracle": scores}, {"oracle": "oracle"}, [])[0][2]


def test_validation_thresholds_take_the_best_f1_and_the_first_of_equals():
    # F1 rises to threshold 1.0 and stays: the first of the equals is chosen
    f1_at = {0.5: (1, 4, 4), 1.0: (3, 1, 1), 1.5: (3, 1, 1)}
    chosen = report.validation_thresholds(lambda est, t: np.array([[f1_at[t]]]), [0.5, 1.0, 1.5])
    assert chosen == {est: 1.0 for est in ESTIMATORS}

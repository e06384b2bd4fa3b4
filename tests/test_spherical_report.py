"""What notebook 05 reports (``thesislib.spherical.report``), on hand-made run histories."""

import numpy as np
import pytest

from thesislib.spherical import report
from thesislib.stats import family_confidence


def _history(level: float, seed: int) -> dict:
    # three evaluations 0, 10 and 20 s in; the error falls to `level` (per cap, four caps)
    rng = np.random.default_rng(seed)
    errors = [level * f + rng.random(4) for f in (3.0, 2.0, 1.0)]
    return {"time_s": [0.0, 10.0, 20.0], "epoch": [0, 1, 2], "epochs": 2, "val_errors": errors, "test_errors": errors}


def _histories() -> dict:
    return {"spherical": {"3": [_history(5.0, r) for r in range(3)], "5": [_history(1.0, r) for r in range(3)]},
            "planar": {"3": [_history(4.0, r) for r in range(3)], "5": [_history(6.0, r) for r in range(3)]}}


def test_curve_metrics_read_the_budget_and_ten_seconds_and_choose_c_on_validation():
    m = report.curve_metrics(_histories(), 15.0)
    assert m["epochs_within_budget"]["planar"]["3"] == [1, 1, 1] and m["epochs"]["spherical"]["5"] == [2, 2, 2]
    assert m["p20_error_at_10s"]["spherical"]["5"] < m["p20_error_at_10s"]["spherical"]["3"]
    assert report.best_c(m["val_mean_error_at_budget"], "spherical") == "5"
    assert report.best_c(m["val_mean_error_at_budget"], "planar") == "3"
    assert report.errors_of_runs(_histories()["planar"]["3"], seconds=30.0) is None  # stopped at 20 s


def test_the_chosen_cs_are_the_primary_at_95_and_the_rest_one_family():
    h = _histories()
    val = report.curve_metrics(h, 15.0)["val_mean_error_at_budget"]
    chosen, headline, by_c, family = report.spherical_comparisons(h, [3, 5], val, 15.0, 2, {"smallest_effect": 1.0})
    assert chosen == {"spherical": "5", "planar": "3", "spherical_p20": "5", "planar_p20": "3"}
    assert family == pytest.approx(family_confidence(5))
    p20 = headline["p20_at_budget"]  # Figure 4.8's reading: the 20th percentile over runs, by bootstrap
    means = {k: report.errors_of_runs(h[k][chosen[f"{k}_p20"]], seconds=15.0).mean(1) for k in ("spherical", "planar")}
    assert p20.effect == pytest.approx(np.percentile(means["planar"], 20) - np.percentile(means["spherical"], 20))
    assert p20.method == "bootstrap" and p20.verdict == "exploratory" and p20.low <= p20.effect <= p20.high
    assert headline["at_budget"].confidence == 0.95 and headline["at_epochs"].confidence == pytest.approx(family)
    assert headline["at_budget"].effect > 0  # spherical c = 5 lower than planar c = 3
    assert set(by_c["at_epochs"]) == {"3", "5"} and by_c["at_budget"]["3"].effect < 0


def test_errors_are_formatted_as_percentages_and_missing_ones_as_a_dash():
    assert report.format_error(7.25) == "7.2 %" and report.format_error(12.0) == "12.0 %"
    assert report.format_error(None) == "—"


def test_the_error_table_has_the_ten_second_columns_unless_the_budget_is_ten_seconds():
    m = {"p20_error_at_10s": {"planar": {"3": 9.0}, "spherical": {"3": None}},
         "p20_error_at_budget": {"planar": {"3": 4.0}, "spherical": {"3": 3.5}},
         "epochs_within_budget": {"planar": {"3": [2, 4, 9]}, "spherical": {"3": [1, 2]}}}
    lines = report.error_table(m, [3], 20.0).splitlines()
    assert lines[0] == ("| c | planar, 10 s | spherical, 10 s | planar, 20 s | spherical, 20 s "
                        "| epochs within the budget (planar / spherical) |")
    assert lines[2] == "| 3 | 9.0 % | — | 4.0 % | 3.5 % | 4 / 2 |"  # medians 4 and 1.5 (to even: 2)
    lines = report.error_table(m, [3], 10.0).splitlines()
    assert lines[0] == "| c | planar, 10 s | spherical, 10 s | epochs within the budget (planar / spherical) |"
    assert lines[2] == "| 3 | 4.0 % | 3.5 % | 4 / 2 |"  # the errors at the budget

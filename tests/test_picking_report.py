"""What notebook 09 reports (``thesislib.binpicking.picking.report``), on hand-made episodes."""

import numpy as np
import pytest

from thesislib.binpicking.picking import report
from thesislib.stats import family_confidence


def test_an_interval_is_clipped_to_its_range_and_an_unbounded_one_says_so():
    assert report.interval_text({"value": 0.9, "low": 0.7, "high": 1.1}, 2, 0, 1) == "0.90 [0.70, 1.00]"
    assert report.interval_text({"value": 0.5, "low": -np.inf, "high": np.inf}) == "0.50 (no spread)"


def _outcomes():
    # 40 episodes, one seed per policy without a model, two seeds of each learned one
    rng = np.random.default_rng(0)
    table = {"oracle": rng.random((1, 40)) < 0.8, "direct": rng.random((1, 40)) < 0.3,
             "gn": rng.random((2, 40)) < 0.5, "baseline": rng.random((2, 40)) < 0.4}
    return lambda policy, key: table[policy].astype(float)


def test_only_the_questions_whose_policies_ran_are_asked_and_only_the_primary_is_at_95():
    per_episode = _outcomes()
    comparisons, rows, family = report.policy_comparisons(per_episode, ["oracle", "direct", "gn", "baseline"],
                                                          "gn_vs_baseline_success", 0.05)
    asked = {"oracle_vs_direct_success", "gn_vs_baseline_success", "oracle_vs_gn_success",
             "oracle_vs_baseline_success", "gn_vs_baseline_disturbance_m", "gn_vs_baseline_unnecessary"}
    assert set(comparisons) == asked and len(rows) == len(asked)
    assert family == pytest.approx(family_confidence(len(asked) - 1))
    assert comparisons["gn_vs_baseline_success"]["confidence"] == 0.95
    assert comparisons["oracle_vs_direct_success"]["confidence"] == pytest.approx(family)
    assert comparisons["oracle_vs_direct_success"]["question"].startswith("clearing what the ground truth says")
    assert comparisons["gn_vs_baseline_disturbance_m"]["smallest_effect"] is None  # δ is a success rate's


def test_the_found_only_primary_is_kept_inconclusive_when_no_target_was_found():
    table = {"gn_budget": np.zeros((2, 6)), "baseline_budget": np.zeros((2, 6)), "target_missed": np.ones((2, 6))}
    per_episode = lambda policy, key: table["target_missed" if key == "target_missed" else policy]
    primary = "gn_budget_vs_baseline_budget_success_found"
    comparisons, rows, _ = report.policy_comparisons(per_episode, ["gn_budget", "baseline_budget"], primary, 0.05)
    c = comparisons[primary]
    assert c["verdict"] == "inconclusive" and c["items"] == 0 and c["episodes"] == 0 and np.isnan(c["effect"])
    assert c["confidence"] == 0.95 and c["smallest_effect"] == 0.05 and c["low"] == -np.inf
    assert comparisons["gn_budget_vs_baseline_budget_success"]["items"] == 6  # on every episode it still reads


def test_success_by_group_counts_each_episode_in_its_groups():
    info = [{"cycle": True, "occluded_boundary": False, "small_overlap": False, "movers_outside_graph": 0,
             "family": "bin"},
            {"cycle": False, "occluded_boundary": False, "small_overlap": False, "movers_outside_graph": 2,
             "family": "table"}]
    per_episode = lambda policy, key: np.array([[1.0, 0.0]])
    groups, rows = report.by_group(info, per_episode, ["oracle"], ["bin", "table"])
    assert {g: v["episodes"] for g, v in groups.items()} == {
        "cycle": 1, "occluded boundary": 0, "small overlap": 0, "none of these": 1,
        "a mover outside the visual graph": 1, "every mover in the visual graph": 1, "family bin": 1,
        "family table": 1}
    assert groups["cycle"]["oracle"]["success"]["value"] == 1.0
    assert groups["small overlap"]["oracle"] == {"success": None, "removed": None, "disturbance_m": None}
    assert rows[2] == ["small overlap", 0, "—"]

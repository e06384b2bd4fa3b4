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


def test_a_scenes_targets_are_resampled_whole():
    from thesislib.binpicking.picking.simulation import cluster_members, compare_policies, mean_interval

    assert [m.tolist() for m in cluster_members([5, 3, 5, 7], 4)] == [[0, 2], [1], [3]]  # first appearance
    assert [m.tolist() for m in cluster_members(None, 3)] == [[0], [1], [2]]
    with pytest.raises(ValueError, match="clusters"):
        cluster_members([1, 2], 3)
    # 20 scenes of two targets that always succeed or fail together: half as much evidence as 40 scenes
    together = np.repeat(np.random.default_rng(0).random(20) < 0.5, 2).astype(float)
    scenes = np.repeat(np.arange(20), 2)
    alone, whole = mean_interval(together), mean_interval(together, scenes)
    assert alone["value"] == whole["value"] and whole["high"] - whole["low"] > 1.3 * (alone["high"] - alone["low"])
    # 5 scenes whose two targets both succeed one way: 10 discordant episodes but only 5 discordant scenes
    better, worse = np.repeat(np.r_[np.ones(5), np.zeros(15)], 2), np.zeros(40)
    assert compare_policies(better, worse)["verdict"] == "agrees"  # 10 of 10: one-sided p = 1/1024
    clustered = compare_policies(better, worse, clusters=scenes)
    assert clustered["items"] == 40 and clustered["interval_over"].startswith("scenes (the clusters' jackknife")
    assert clustered["verdict"] == "inconclusive"  # 5 of 5 scenes: p = 1/32, not below (1 - 0.95) / 4
    cost = compare_policies(np.zeros(40), together, lower_is_better=True, clusters=scenes)  # a cost: scene means
    assert cost["items"] == 20 and cost["effect"] == pytest.approx(together.mean())


class _Scene:
    """A stand-in for PickingScene: its obstructed objects and which lie on a cycle."""

    def __init__(self, targets, on_cycle=()):
        self._targets, self._cycle = list(targets), set(on_cycle)

    def targets(self):
        return self._targets

    def difficulty(self, target):
        return {"cycle": target in self._cycle}


def test_the_targets_put_one_on_a_cycle_first_and_the_rest_at_random():
    from thesislib.binpicking.picking.simulation import choose_targets

    rng = np.random.default_rng(0)
    assert choose_targets(_Scene([]), rng, 3) == []
    for seed in range(20):
        chosen = choose_targets(_Scene([1, 4, 6, 9], on_cycle=[6, 9]), np.random.default_rng(seed), 2)
        assert chosen[0] in (6, 9) and len(set(chosen)) == 2 and set(chosen) <= {1, 4, 6, 9}
    assert sorted(choose_targets(_Scene([2, 3]), rng, 5)) == [2, 3]  # at most the obstructed objects
    firsts = {choose_targets(_Scene([1, 2, 3]), np.random.default_rng(s), 1)[0] for s in range(30)}
    assert firsts == {1, 2, 3}
    with pytest.raises(ValueError, match="k"):
        choose_targets(_Scene([1]), rng, 0)


def test_the_budget_shortfall_counts_found_episodes_with_fewer_removals_than_the_oracle():
    per = {"oracle": {"removed": np.array([[2.0, 1.0, 3.0, 1.0]]), "target_missed": np.zeros((1, 4))},
           "gn_budget": {"removed": np.array([[1.0, 1.0, 0.0, 1.0]]), "target_missed": np.array([[0, 0, 1, 0.0]])},
           "baseline_budget": {"removed": np.array([[2.0, 1.0, 3.0, 1.0]]), "target_missed": np.zeros((1, 4))}}
    # the GN's third episode missed its target: not counted; of the three found, one fell short
    assert report.budget_shortfall(per) == {"gn_budget": {"share": pytest.approx(1 / 3), "found": 3},
                                            "baseline_budget": {"share": 0.0, "found": 4}}
    assert report.budget_shortfall({"gn_budget": per["gn_budget"]}) == {}


def test_scenes_of_two_families_are_different_clusters_though_they_share_seeds():
    from thesislib.binpicking.picking.clusters import scene_clusters

    episodes = [{"family": "bin", "seed": 7}, {"family": "bin", "seed": 7}, {"family": "table", "seed": 7},
                {"family": "table", "seed": 8}, {}, {}]
    assert scene_clusters(episodes).tolist() == [0, 0, 1, 2, 3, 4]  # an episode without a seed stands alone

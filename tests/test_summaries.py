"""The notebooks' closing summaries name a winner only where a verdict names one: each summary
function is fed metrics whose means favour one arm strongly while every comparison is
inconclusive, and must then name no winner; fed the same metrics with verdicts that agree, it must."""

import pytest

from thesislib.binpicking.report import GAP_STEPS
from thesislib.binpicking.summaries import ALL_PAIRS, LEARNED, POLICY_NAMES, picking_order, relationship_models
from thesislib.claims import in_words
from thesislib.spherical.summaries import lower_at_budget, spherical_disks
from thesislib.stats import VERDICTS, Comparison
from thesislib.traffic.summaries import close_calls, spherical_distances, vehicle_distances

WINNER_WORDS = ("does better", "ranks", "the best", "wins", "beats", "outperform")


def _comparison(verdict: str) -> dict:
    low, high = {"inconclusive": (-0.1, 0.3), "agrees": (0.05, 0.3)}[verdict]
    return Comparison(0.1, low, high, 5, 40, verdict, "jackknife", 0.95, 0.05, None, 4.0).as_dict()


def _vehicle_distances(v):
    levels = {f"{k:.2f}": _comparison(v) for k in (0.0, 0.2, 0.4)}
    metrics = {"test_mae_m": {"pixels": [0.5] * 5, "control": [1.5] * 5, "no_pixel": [1.6] * 5},
               "comparisons": {k: _comparison(v) for k in ("pixels_vs_control", "pixels_vs_no_pixel",
                                                           "control_vs_no_pixel", "pixels_vs_control_over_noise")}
               | {"pixels_vs_control_by_noise": levels},
               "extras": {"closest_target": {"closest_target": [1.0, 1.2], "closest_target_close_pairs": [None, 0.8]},
                          "mask_boxes": {"mask_vs_corners": _comparison(v)}}}
    return vehicle_distances(metrics, {"runs_pixels": 5, "runs_no_pixel": 5, "k_noise": 0.2})


def _spherical_distances(v):
    arms = ("rays_only", "planar", "normalised", "spherical", "planar_pixel_coords")
    tests = ("seen", "unseen", "extrapolated")
    errors = lambda i: {t: [1.0 + i - 0.3 * j] * 5 for j, t in enumerate(tests)}
    names = [f"gap_spherical_vs_planar_{t}" for t in ("unseen", "extrapolated")]
    names += [f"{a}_vs_{b}_{t}" for a, b in (("spherical", "rays_only"), ("spherical", "planar")) for t in tests]
    metrics = {"mae_m": {a: errors(i) for i, a in enumerate(arms)},
               "mae_m_all_poses": {a: errors(i + 2) for i, a in enumerate(("planar", "spherical"))},
               "comparisons": {k: _comparison(v) for k in names},
               "convergence": {"planar/seen": [{"run": 0, "late": True, "improving": True}],
                               "spherical/all": [{"run": 1, "late": False, "improving": False}]},
               "cost": {a: {"seconds_per_epoch": 1.0 + i} for i, a in enumerate(arms)}}
    return spherical_distances(metrics, {"runs": 5, "secondary_runs": 3, "crop_size": 16, "epochs": 36})


def _close_calls(v):
    estimators = ("distance_module", "homography", "pixel_gap", "oracle")
    metrics = {"events": {e: {"precision": {"value": 0.9 - 0.2 * i}, "recall": {"value": 0.8 - 0.2 * i},
                              "f1": 0.85 - 0.2 * i} for i, e in enumerate(estimators)},
               "comparisons": {k: _comparison(v) for k in ("module_vs_homography", "module_vs_pixel_gap",
                                                           "oracle_vs_module")},
               "data": {"test": {"true_events": 120, "hours": 0.7}},
               "location": {e: {"excess": {"value": 0.1, "low": -0.1, "high": 0.3}} for e in estimators},
               "anticipation": {e: {"1": {"ap": 0.9 - 0.1 * i}} for i, e in enumerate(("learned", *estimators))},
               "anticipation_base_rate": {"1": 0.01},
               "anticipation_comparisons": {k: _comparison(v) for k in ("learned_vs_distance_module_1",
                                                                        "learned_vs_ttc_then_distance_1")},
               "warnings": {p: {"per_hour": 40.0 + i, "interval": [30.0, 50.0 + i], "recall": 0.5, "lead_s": 1.0}
                            for i, p in enumerate(("learned", "ttc_then_distance", *estimators))}}
    said = close_calls(metrics, {"ttc_s": 1.5})
    assert "at a recall of 0.5 of the onsets" in said[-1] and "TTC-then-distance 41 [30, 51]" in said[-1]
    assert "the homography's TTC rule 43 [30, 53]" in said[-1]
    return said


def _spherical_disks(v):
    cs = ("1", "3", "13")
    metrics = {"comparisons": {"best_c": {"spherical": "13", "planar": "3"}, "budget_s": 10.0, "epochs": 3,
                               "best_at_budget": _comparison(v), "best_at_epochs": _comparison(v),
                               "by_c_at_budget": {c: _comparison(v) for c in cs},
                               "by_c_at_epochs": {c: _comparison(v) for c in cs}},
               "p20_error_at_budget": {"spherical": {c: 5.0 for c in cs}, "planar": {c: 15.0 for c in cs}}}
    return spherical_disks(metrics, {"budget_s": 10.0, "epochs": 3})


def _picking_order(v):
    policies = ("oracle", "gn_budget", "baseline_budget", "gn", "baseline", "gn_closed", "baseline_closed", "depth",
                "random", "direct")
    metrics = {"policies": {p: {"success": 0.9 if p.startswith("gn") else 0.2, "removed": 2.0, "unnecessary": 0.5,
                                "target_missed": 0.3} for p in policies},
               "comparisons": {k: _comparison(v) for k in ("oracle_vs_direct_success", "oracle_vs_random_success",
                                                           "gn_budget_vs_baseline_budget_success",
                                                           "gn_vs_baseline_success",
                                                           "gn_closed_vs_baseline_closed_success",
                                                           "gn_vs_depth_success")}
               | {"gn_budget_vs_baseline_budget_success_found": _comparison(v) | {"episodes": 21}},
               "episodes": [{"family": "bin"}, {"family": "table"}],
               "models": {"bin": {k: [{"test_f1_pred_boxes": 0.6 if k == "gn" else 0.2}] for k in LEARNED}}}
    said = picking_order(metrics, {"n_scenes": 12, "model_runs": 5}, skipped=1)
    primary = next(line for line in said if "the oracle's budget" in line)
    assert "on the 21 episodes whose target the detector found" in primary and "on every episode" in primary
    assert not any("matched removals" in line for line in said)  # the matched baseline was not played
    return said


def _relationship_models(v):
    f1 = lambda x: {"test_pred_boxes": [x] * 5, "test_gt_boxes": [2 * x] * 5, "test_ap_gt_boxes": [x] * 5,
                    "test_pred_boxes_no_fragments": [x] * 5}
    families = ("bin", "table")
    fit = {"k": 1.5, "a": 1e-4}
    metrics = {"comparisons": {f: {k: _comparison(v) for k in ("f1_pred_boxes", "f1_gt_boxes", "ap_gt_boxes")}
                               for f in families},
               "f1": {f: {"gn": f1(0.6), "baseline": f1(0.1)} for f in families},
               "trivial": {f: {"pred": {"all_positive": {"f1": 0.05}, "oracle": {"f1": 0.7}}} for f in families},
               "detector": {"rgb": {f: {"ap50": 0.8} for f in families} | {"iterations": 1500, "training_scenes": 288,
                                                                           "held_out_ap": 0.75}}, "rgbd": {},
               "fold_detectors": {"fold 0": {"iterations": 750, "training_scenes": 144, "held_out_ap": 0.64}},
               "curves": {f: {"gn": [{"iterations": [0, 80, 400], "train": [0.1, 0.4, 0.7],
                                      "val_gt_boxes": [0.3, 0.42, 0.43]}]} for f in families},
               "gap_steps": {f: {"gn/gt": {"steps": {s: {"f1": 0.6 - 0.1 * k} for k, s in enumerate(GAP_STEPS)},
                                           "comparisons": {s: _comparison(v) for s in GAP_STEPS[1:]},
                                           "transfer": {"share_of_ceiling": 0.5}}} for f in families},
               "ablation_effects": {k: _comparison(v) for k in ("edge box B∩m (vs B∪)", "box embeddings",
                                                                "message passing", ALL_PAIRS)},
               "inference_time_vs_n": {"fit": {"gn": fit, "baseline": fit}, "pairs_fit": {"gn": fit, "baseline": fit},
                                       "fit_from_objects": 8, "objects": [8, 30], "seconds": {"gn": [0.01, 0.05],
                                                                                          "baseline": [0.01, 0.2]}}}
    return relationship_models(metrics, {"runs": 5, "ablation_runs": 5, "ablation_family": "bin"}, True, "cpu")


SUMMARIES = [_vehicle_distances, _spherical_distances, _close_calls, _spherical_disks, _picking_order,
             _relationship_models]


@pytest.mark.parametrize("summary", SUMMARIES, ids=lambda f: f.__name__.strip("_"))
def test_inconclusive_comparisons_name_no_winner(summary):
    text = "\n".join(summary("inconclusive")).lower()
    for word in WINNER_WORDS:
        assert word not in text, f"{word!r} in a summary whose comparisons are all inconclusive:\n{text}"
    assert "not distinguished at this scale" in text or "inconclusive" in text
    assert "indistinguishable" not in text  # inconclusive is "not distinguished at this scale", not "the same"


@pytest.mark.parametrize("summary", SUMMARIES, ids=lambda f: f.__name__.strip("_"))
def test_agreeing_comparisons_are_said(summary):
    text = "\n".join(summary("agrees"))
    assert "agrees" in text and "inconclusive" not in text


def test_in_words_follows_the_verdict_alone():
    for verdict in VERDICTS:
        c = Comparison(0.4, -0.2, 1.0, 3, 10, verdict, "jackknife", 0.95)
        said = in_words(c, "A", "B")
        assert verdict in said
        assert ("does better" in said) == (verdict in ("agrees", "differs"))
        assert said.startswith("B does better") == (verdict == "differs")
    assert "no verdict" in in_words(Comparison(0.4, 0.1, 1.0, 1, 10, "exploratory", "jackknife", 0.95), "A", "B")


def test_in_words_says_inconclusive_is_not_distinguished_and_an_open_smaller_has_no_direction():
    said = in_words(Comparison(0.1, -0.2, 0.4, 5, 40, "inconclusive", "jackknife", 0.95), "A", "B")
    assert "A and B are not distinguished at this scale" in said and "indistinguishable" not in said
    open_ = in_words(Comparison(0.1, -0.05, 0.2, 5, 40, "smaller", "jackknife", 0.95, 0.03, 0.3), "A", "B")
    assert "excluded from above" in open_ and "not established, the interval includes 0" in open_
    above = in_words(Comparison(0.1, 0.05, 0.2, 5, 40, "smaller", "jackknife", 0.95, 0.03, 0.3), "A", "B")
    assert "excluded from above" in above and "not established" not in above


def test_lower_at_budget_counts_intervals_not_means():
    by_c = {"1": _comparison("agrees"), "3": _comparison("inconclusive"),
            "13": Comparison(-0.3, -0.5, -0.1, 5, 40, "differs", "jackknife", 0.95).as_dict()}
    assert lower_at_budget(by_c) == {"wins": 1, "losses": 1, "of": 3}


def test_the_summary_module_names_every_policy():
    from thesislib.binpicking.picking.policies import LEARNED as PICKING_LEARNED, POLICIES

    assert LEARNED == PICKING_LEARNED and set(POLICY_NAMES) == set(POLICIES)


def test_the_maps_sentence_says_when_no_map_beats_exposure():
    from thesislib.traffic.summaries import _map_excess

    below = {"oracle": {"excess": {"value": -0.1, "low": -0.3, "high": 0.1}},
             "homography": {"excess": {"value": -0.5, "low": -0.7, "high": -0.3}}}
    said = _map_excess(below, lambda e: e)
    assert "below the exposure map's for homography" in said and "no map, the oracle's included" in said
    mixed = {"oracle": {"excess": {"value": 0.2, "low": 0.1, "high": 0.3}}, **{"homography": below["homography"]}}
    said = _map_excess(mixed, lambda e: e)
    assert "above it for oracle" in said and "no map" not in said


def test_the_graph_metrics_summary_says_a_score_moved_only_when_it_did():
    from thesislib.graphs.summaries import graph_metrics

    def sweep(falls: str, kinds: str, moved: bool) -> dict:
        stays = "precision" if falls == "recall" else "recall"
        return {"rates": [0.0, 0.4], "thesis": {falls: [0.9, 0.5], stays: [0.8, 0.7 if moved else 0.8], "f1": [0.85, 0.6]},
                "vmrn": {"image_accuracy": [0.5, 0.2]}, kinds: {str(k): [0, k] for k in range(1, 5)}}
    lines = graph_metrics(sweep("recall", "fn_types", False), sweep("precision", "fp_types", True), 0.05)
    assert "(unchanged: missing objects lowers only the recall)" in lines[0]
    assert "recall moves too" in lines[1] and "edge_error = 0.05" in lines[1]
    assert "Types 2–4 are 90% of the false negatives" in lines[0]  # (2 + 3 + 4) / (1 + 2 + 3 + 4)

"""What notebook 03 reports (``thesislib.binpicking.report``), against hand-made cases: the
detector's scores with and without fragments, recall by visible area, the ablation's rows and
effects, and tables with a row per case."""

import numpy as np
import pytest
import torch

from thesislib.binpicking import report
from thesislib.binpicking.relations.training import SceneRecord
from thesislib.stats import family_confidence


def _records(detections, visible):
    boxes = np.array([[0, 0, 20, 20], [40, 40, 60, 60]], np.float32)
    labels = [{"boxes": boxes, "visible_pixels": np.asarray(visible, float), "edges": np.array([[0, 1]])}]
    kept = [b[s >= 0.5] for b, s in detections]
    record = SceneRecord(torch.zeros(1, 1, 1), torch.as_tensor(boxes), np.zeros((0, 2), np.int64), kept[0])
    return {"labels": labels, "slices": {"val": slice(0, 1), "test": slice(0, 1)}, "val": [record],
            "detections": {"test": detections}}


def test_detector_scores_with_and_without_fragments():
    found = [(np.array([[0, 0, 20, 20], [100, 100, 120, 120]], np.float32), np.array([0.9, 0.2], np.float32))]
    records = _records(found, [400, 40])
    scores = report.detector_scores(records, 0.5, [np.array([False, True])])
    # one object of two found at rank 1, then a false box: AP 0.5; without the second object (a fragment) 1
    assert scores["ap50"] == pytest.approx(0.5) and scores["recall_all"] == pytest.approx(0.5)
    assert scores["ap50_without_fragments"] == pytest.approx(1.0)
    assert scores["kept_per_image"] == 1 and scores["objects_per_image"] == 2
    # object 1, obstructed by object 0, has no kept box
    assert scores["obstructed_recall"] == 0 and scores["obstructed_objects"] == 1 and scores["recall_assigned"] == 0.5
    assert "ap50_without_fragments" not in report.detector_scores(records, 0.5, None)


def test_recall_by_visible_pixels_counts_each_object_in_its_bin():
    found = [(np.array([[0, 0, 20, 20]], np.float32), np.array([0.9], np.float32))]
    edges = report.visibility_bins(256)
    out = report.recall_by_visibility(_records(found, [400, 40]), edges)
    assert out["objects"] == [1, 0, 1, 0, 0, 0]  # 40 px in [0, 100), 400 px in [250, 500)
    assert out["recall"] == [0.0, None, 1.0, None, None, None]


def _counts(seed, runs=3, scenes=6):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 5, size=(runs, scenes, 3))


def test_the_ablation_reads_every_variant_and_its_effects_are_one_family():
    runs = 3
    scores, outputs = {}, {}
    for i, (variant, pair_set) in enumerate(report.ABLATION_VARIANTS):
        counts = _counts(i, runs)
        for k in range(runs):
            scores[(variant, pair_set, k)] = {"gt": {"val_f1": 0.1 * k, "test_f1": 0.2, "test_ap": 0.3,
                                                     "counts": counts[k]}}
            outputs[(variant, pair_set, k)] = {"seconds": 1.0 + k}
    rows, counts = report.ablation_metrics(scores, outputs, runs)
    assert len(rows) == 9 and rows["B∪+emb+mp (all pairs)"]["seconds"] == [1.0, 2.0, 3.0]
    assert counts["B∩m+emb+mp"].shape == (runs, 6, 3)
    effects = report.ablation_effects(counts)
    assert len(effects) == 4
    assert effects["message passing"]["confidence"] == pytest.approx(family_confidence(3))
    assert effects[report.ALL_PAIRS]["confidence"] == pytest.approx(0.95)
    variants, factors = report.ablation_tables(rows, effects)
    assert variants.count("\n") == 9 + 1 and factors.count("\n") == 4 + 1  # a header, its rule, a row each


def test_the_comparison_table_leaves_out_undefined_comparisons():
    c = {"effect": 0.1, "low": 0.0, "high": 0.2, "n": 5, "verdict": "agrees"}
    table = report.comparisons_table({"bin": {"f1_pred_boxes": c, "ap_gt_boxes": None}})
    assert table.count("\n") == 2 and "detector's boxes" in table


def test_obstructed_recall_counts_the_heads_of_true_edges_once():
    boxes = np.array([[0, 0, 20, 20], [40, 40, 60, 60], [0, 40, 20, 60]], np.float32)
    labels = [{"boxes": boxes, "edges": np.array([[0, 1], [2, 1], [1, 2]])}]  # heads: objects 1 and 2
    found = report.obstructed_recall(labels, [boxes[[1, 0]] + 1.0])
    assert found == {"obstructed_recall": 0.5, "obstructed_objects": 2, "recall_assigned": 2 / 3}
    assert report.obstructed_recall(labels, [np.zeros((0, 4), np.float32)])["obstructed_recall"] == 0


def _arm(val, test, counts):
    return {"val_pred_boxes": val, "test_pred_boxes": test, "test_gt_boxes": [0.4] * len(test),
            "counts_pred": counts}


def test_the_end_to_end_arm_is_chosen_on_validation_and_compared_with_its_models_gt_arm():
    rng = np.random.default_rng(0)
    counts = lambda tp: np.stack([np.stack([rng.integers(tp, tp + 3, 20), rng.integers(3, 6, 20),
                                            rng.integers(3, 6, 20)], 1) for _ in range(3)]).tolist()
    arms = {"baseline/gt": _arm([0.1] * 3, [0.1] * 3, counts(1)), "gn/gt": _arm([0.2] * 3, [0.3] * 3, counts(2)),
            "gn/detections": _arm([0.25] * 3, [0.2] * 3, counts(6)), "gn/mix": _arm([0.9], [0.9], counts(1)[:1])}
    e = report.end_to_end(arms, ("gn/mix",), ceiling=0.5, detector={"obstructed_recall": 0.6, "ap50": 0.7})
    # the mix's validation F1 is highest but it is exploratory; the test scores never choose
    assert e["best_arm"] == "gn/detections" and e["pred_box_f1"] == pytest.approx(0.2)
    assert e["gt_box_f1"] == pytest.approx(0.4) and e["share_of_ceiling"] == pytest.approx(0.4)
    c = report.detection_comparisons(arms, {"smallest_effect": 0.03, "thesis_effect": None}, ("gn/mix",))
    assert set(c) == {"gn_detections_vs_gt", "gn_mix_vs_gt"}
    assert c["gn_mix_vs_gt"]["verdict"] == "exploratory" and c["gn_detections_vs_gt"]["effect"] > 0
    assert c["gn_detections_vs_gt"]["n"] == 3


def test_arms_without_enough_runs_are_exploratory():
    assert report.exploratory_arms({"mix_runs": 1, "detection_runs": 5}) == ("gn/mix",)
    assert report.exploratory_arms({"mix_runs": 5, "detection_runs": 5}) == ()
    assert set(report.exploratory_arms({"mix_runs": 1, "detection_runs": 1})) == {"gn/mix", "baseline/detections",
                                                                                  "gn/detections"}


def test_only_the_first_familys_gn_is_primary_and_the_others_are_one_bonferroni_family():
    rng = np.random.default_rng(1)
    counts = lambda: np.stack([np.stack([rng.integers(1, 4, 20), rng.integers(3, 6, 20), rng.integers(3, 6, 20)], 1)
                               for _ in range(3)]).tolist()
    scores = lambda: {"val_pred_boxes": [0.1] * 3, "test_pred_boxes": [0.1] * 3, "test_gt_boxes": [0.3] * 3,
                      "counts_pred": counts()}
    run = lambda a: {"pred": {"val_f1": 0.1, "test_f1": 0.1, "counts": np.array(a["counts_pred"][0])},
                     "gt": {"test_f1": 0.3}}
    main = {(f, kind, k): run(scores()) for f in ("bin", "table") for kind in ("gn", "baseline") for k in range(3)}
    detected = {(f, arm, k): run(scores()) for f in ("bin", "table") for arm in ("gn/detections", "baseline/detections")
                for k in range(3)}
    params = {"runs": 3, "detection_runs": 3, "mix_runs": 0}
    metrics = {"trivial": {f: {"pred": {"oracle": {"f1": 0.5}}} for f in ("bin", "table")},
               "detector": {"rgb": {f: {"obstructed_recall": 0.5, "ap50": 0.7} for f in ("bin", "table")}}}
    trained, headline = report.end_to_end_metrics(["bin", "table"], main, detected, params,
                                                  {"smallest_effect": 0.03, "thesis_effect": None}, metrics)
    levels = {(f, name): c["confidence"] for f, t in trained.items() for name, c in t["comparisons"].items()}
    assert levels.pop(("bin", "gn_detections_vs_gt")) == 0.95
    assert all(v == pytest.approx(family_confidence(3)) for v in levels.values()) and len(levels) == 3  # secondary
    assert headline["bin"]["best_arm"] in {"gn/gt", "baseline/gt", "gn/detections", "baseline/detections"}

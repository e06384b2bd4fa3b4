"""What notebook 03 reports (``thesislib.binpicking.report``), against hand-made cases: the
detector's scores with and without fragments, recall by visible area, the ablation's rows and
effects, and tables with a row per case."""

import numpy as np
import pytest
import torch

from thesislib.binpicking import report
from thesislib.binpicking.pipeline import ArmRuns
from thesislib.binpicking.relations.gap import _step_counts
from thesislib.binpicking.summaries import ALL_PAIRS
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
    assert effects[ALL_PAIRS]["confidence"] == pytest.approx(0.95)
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
    assert report.exploratory_arms({"mix_runs": 1, "detection_runs": 5, "baseline_detection_runs": 5}) == ("gn/mix",)
    assert report.exploratory_arms({"mix_runs": 5, "detection_runs": 5, "baseline_detection_runs": 5}) == ()
    assert set(report.exploratory_arms({"mix_runs": 1, "detection_runs": 1, "baseline_detection_runs": 1})) == {"gn/mix", "baseline/detections",
                                                                                  "gn/detections"}


def test_only_the_first_familys_gn_is_primary_and_the_others_are_one_bonferroni_family():
    rng = np.random.default_rng(1)
    counts = lambda: np.stack([np.stack([rng.integers(1, 4, 20), rng.integers(3, 6, 20), rng.integers(3, 6, 20)], 1)
                               for _ in range(3)]).tolist()
    scores = lambda: {"val_pred_boxes": [0.1] * 3, "test_pred_boxes": [0.1] * 3, "test_gt_boxes": [0.3] * 3,
                      "counts_pred": counts()}
    run = lambda a: {"pred": {"val_f1": 0.1, "test_f1": 0.1, "counts": np.array(a["counts_pred"][0])},
                     "gt": {"test_f1": 0.3}}
    runs = lambda arms: ArmRuns(jobs={}, outputs={}, cached={},
                                scores={f: {a: [run(scores()) for _ in range(3)] for a in arms} for f in ("bin", "table")})
    main, detected = runs(("gn/gt", "baseline/gt")), runs(("gn/detections", "baseline/detections"))
    params = {"runs": 3, "detection_runs": 3, "mix_runs": 0, "baseline_detection_runs": 3}
    metrics = {"trivial": {f: {"pred": {"oracle": {"f1": 0.5}}} for f in ("bin", "table")},
               "detector": {"rgb": {f: {"obstructed_recall": 0.5, "ap50": 0.7} for f in ("bin", "table")}}}
    trained, headline = report.end_to_end_metrics(["bin", "table"], [main, detected], params,
                                                  {"smallest_effect": 0.03, "thesis_effect": None}, metrics)
    assert list(trained["bin"]["arms"]) == ["baseline/gt", "gn/gt", "baseline/detections", "gn/detections"]  # ARMS
    levels = {(f, name): c["confidence"] for f, t in trained.items() for name, c in t["comparisons"].items()}
    assert levels.pop(("bin", "gn_detections_vs_gt")) == 0.95
    assert all(v == pytest.approx(family_confidence(3)) for v in levels.values()) and len(levels) == 3  # secondary
    assert headline["bin"]["best_arm"] in {"gn/gt", "baseline/gt", "gn/detections", "baseline/detections"}


class _LeftOfOverlapping(torch.nn.Module):
    """A stand-in relationship module: a -> b exactly when box a starts left of box b and their
    x-extents overlap (logits ±10), on any boxes it is given."""

    def forward(self, features, boxes, image_size):
        out = []
        for b in boxes:
            pairs = torch.tensor([(i, j) for i in range(len(b)) for j in range(len(b)) if i != j],
                                 dtype=torch.int64).reshape(-1, 2)
            left = b[pairs[:, 0], 0] < b[pairs[:, 1], 0]
            overlap = torch.minimum(b[pairs[:, 0], 2], b[pairs[:, 1], 2]) > torch.maximum(b[pairs[:, 0], 0],
                                                                                          b[pairs[:, 1], 0])
            out.append((pairs, torch.where(left & overlap, 10.0, -10.0)))
        return out


def _gap_scene():
    # objects A, B, C in a row; true edges A -> B -> C. The detector finds A exactly, C shifted by one
    # pixel, misses B, and keeps a box D over B's upper part (IoU 0.48 with B: assigned to nothing)
    gt = torch.tensor([[0, 0, 20, 20], [10, 0, 30, 20], [20, 0, 40, 20]], dtype=torch.float32)
    pred = np.array([[0, 0, 20, 20], [21, 0, 41, 20], [14, 0, 30, 12]], np.float32)
    return SceneRecord(torch.zeros(1, 4, 4), gt, np.array([[0, 1], [1, 2]]), pred)


def test_each_gap_step_changes_one_thing_and_is_scored_against_every_true_edge():
    r = _gap_scene()
    assert np.array_equal(report.gap_records([r], "found_objects")[0].pred_boxes, r.boxes.numpy()[[0, 2]])
    assert np.array_equal(report.gap_records([r], "found_detections")[0].pred_boxes, r.pred_boxes[:2])
    assert report.gap_records([r], "detections")[0] is r
    # both predicted edges touch B, which the detector missed; a pair of found objects stays, renumbered
    kept, renumbered = report.misses_removed(r, np.array([[0, 1], [1, 2], [2, 0]]))
    assert kept.tolist() == [False, False, True] and renumbered.tolist() == [[1, 0]]
    model = _LeftOfOverlapping()
    counts = {step: _step_counts(model, [r], [r], 64, step).tolist() for step in report.GAP_STEPS}
    # (tp, fp, fn): perfect with every box; both edges lost with B; D draws A -> D and D -> C
    assert counts == {"gt": [[2, 0, 0]], "misses_removed": [[0, 0, 2]], "found_objects": [[0, 0, 2]],
                      "found_detections": [[0, 0, 2]], "detections": [[0, 2, 2]]}
    # the first and last steps are the run's own scores: a run's counts with both kinds of box, read as given
    scores = {"gt": {"threshold": 0.5, "counts": np.array(counts["gt"])},
              "pred": {"threshold": 0.5, "counts": np.array([[1, 1, 1]])}}  # not what predicting gives
    gap = report.gap_steps([(model, scores), (model, scores)], [r], [r], 64, {"smallest_effect": 0.03}, 0.0)
    assert gap["steps"]["detections"]["f1"] == pytest.approx(0.5)
    assert gap["steps"]["gt"] == {"f1": 1.0, "f1_runs": [1.0, 1.0]}
    assert report.gap_steps([(model, scores)], [r], [r], 64, {}, 0.0)["comparisons"]["detections"]["n"] == 1
    assert list(gap["comparisons"]) == list(report.GAP_STEPS[1:])
    assert gap["comparisons"]["misses_removed"]["effect"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="step must be one of"):
        report.gap_records([r], "ground truth")


def test_a_scene_where_the_detector_finds_nothing_loses_every_edge_at_every_step():
    r = _gap_scene()
    empty = SceneRecord(r.features, r.boxes, r.edges, np.zeros((0, 4), np.float32))
    counts = {step: _step_counts(_LeftOfOverlapping(), [empty], [empty], 64, step).tolist()
              for step in report.GAP_STEPS[1:]}
    assert all(c == [[0, 0, 2]] for c in counts.values())
    assert report.unassigned_detections([empty]) == {"kept": 0, "unassigned": 0, "loose": 0, "stray_on_missed": 0,
                                                     "duplicate": 0, "part_of_found": 0}


def test_perfect_transfer_keeps_the_modules_f1_as_its_share_of_the_ceiling_when_p_equals_r():
    # 40 true edges, 20 found, 20 false positives: P = R = 0.5
    t = report.transfer_share(np.array([[[20, 20, 20]]]), found_share=0.3)
    assert t["precision"] == t["recall"] == 0.5 and t["share_of_ceiling"] == pytest.approx(0.5)
    # brute force: keep the share s of true and false positives, count every true edge
    tp, fp, fn = 0.3 * 20, 0.3 * 20, 40 - 0.3 * 20
    assert t["f1"] == pytest.approx(2 * tp / (2 * tp + fp + fn))
    skewed = report.transfer_share(np.array([[[20, 60, 20]]]), found_share=0.3)  # P = 0.25, R = 0.5
    tp, fp, fn = 0.3 * 20, 0.3 * 60, 40 - 0.3 * 20
    assert skewed["f1"] == pytest.approx(2 * tp / (2 * tp + fp + fn))
    assert skewed["share_of_ceiling"] == pytest.approx(skewed["f1"] / (2 * 0.3 / 1.3))


def test_an_unassigned_box_is_placed_by_its_nearest_object():
    u = report.unassigned_detections([_gap_scene()])
    # D covers 192 of B's 400 pixels (IoU 0.48), and B has no other box: a loose box of a missed object
    assert u == {"kept": 3, "unassigned": 1, "loose": 1, "stray_on_missed": 0, "duplicate": 0, "part_of_found": 0}
    r = _gap_scene()
    twice = SceneRecord(r.features, r.boxes, r.edges, np.concatenate([r.pred_boxes, [[1, 0, 20, 20]]]))
    assert report.unassigned_detections([twice])["duplicate"] == 1  # a second box on A, IoU 0.95
    table = report.unassigned_table({"bin": u})
    assert "| bin | 3 | 1 | 1 | 0 | 0 | 0 |" in table

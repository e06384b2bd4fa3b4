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
    labels = [{"boxes": boxes, "visible_pixels": np.asarray(visible, float)}]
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

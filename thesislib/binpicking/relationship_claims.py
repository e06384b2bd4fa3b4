"""What notebook 03's claims read from its metrics (a ``MetricsView`` of its results file): each
claim's primary and secondary comparisons and its words for "ours", and the δ of its claims with
their reasons. The claims themselves are declared in :mod:`thesislib.binpicking.chapters`."""

from __future__ import annotations

import math
from typing import Callable

from ..claims import stated
from ..style import span


def mean(values) -> float:
    return sum(values) / len(values)


def box_gap_ours(m) -> str:
    f = m.f1
    return "; ".join(f"`{family}`: GN {mean(f[family]['gn'].test_gt_boxes):.3f} with GT boxes vs "
                     f"{mean(f[family]['gn'].test_pred_boxes):.3f} with predicted boxes" for family in f)


def box_gap_verdict(m) -> str:
    return "; ".join(f"`{family}`: " + stated(c["gn_gt_vs_pred_boxes"], "F1")
                     for family, c in m.comparisons.items())


def gn_ours(family: str) -> Callable:
    def ours(m) -> str:
        gn, baseline, c = m.f1[family]["gn"], m.f1[family]["baseline"], m.comparisons[family]
        return (f"`{family}`, test F1 with predicted boxes: GN {span(gn.test_pred_boxes)} vs baseline "
                f"{span(baseline.test_pred_boxes)}; with GT boxes {span(gn.test_gt_boxes)} vs "
                f"{span(baseline.test_gt_boxes)}, {stated(c['f1_gt_boxes'], 'F1')}; "
                f"AP (GT boxes) {span(gn.test_ap_gt_boxes)} vs {span(baseline.test_ap_gt_boxes)}")
    return ours


def gn_primary(family: str) -> Callable:
    # run k of both models shares seed k and the test scenes: paired by run and by scene
    return lambda m: m.comparisons[family]["f1_pred_boxes"]


def gn_secondary(family: str) -> Callable:
    return lambda m: {"GN − baseline, ground-truth boxes": m.comparisons[family]["f1_gt_boxes"]}


def ceiling_ours(m) -> str:
    f = m.f1
    return "; ".join(f"`{family}`: GN {mean(f[family]['gn'].test_pred_boxes):.3f} against a perfect module's "
                     f"{m.trivial[family]['pred']['oracle'].f1:.3f} on the same detector boxes" for family in f)


def ceiling(family: str) -> Callable:
    return lambda m: m.comparisons[family]["ceiling_vs_gn_pred_boxes"]


def ceiling_secondary(m) -> dict:
    return {f"`{family}`": c["ceiling_vs_gn_pred_boxes"] for family, c in m.comparisons.items() if family != "bin"}


def detections_ours(m) -> str:
    def arm(family: str, name: str) -> str:
        return f"{mean(m.detection_trained[family].arms[name].test_pred_boxes):.3f}"
    return "; ".join(f"`{family}`: GN {arm(family, 'gn/detections')} trained on detections vs "
                     f"{arm(family, 'gn/gt')} on ground truth, both with the detector's boxes"
                     for family in m.detection_trained)


def mix_ours(m) -> str:
    def arm(family: str, name: str) -> str:
        return f"{mean(m.detection_trained[family].arms[name].test_pred_boxes):.3f}"
    return "; ".join(f"`{family}`: GN {arm(family, 'gn/mix')} trained on ground truth and detections vs "
                     f"{arm(family, 'gn/gt')} on ground truth alone, both with the detector's boxes"
                     for family in m.detection_trained if "gn/mix" in m.detection_trained[family].arms)


def trained_on(comparison: str, family: str) -> Callable:
    return lambda m: m.detection_trained[family].comparisons[comparison]




def trained_secondary(comparison: str) -> Callable:
    def secondary(m) -> dict:
        model, training = comparison.split("_")[:2]
        return {f"`{family}`" + ("" if name.startswith(f"{model}_") else f", {name.split('_')[0]}, "
                                 f"{name.split('_')[1]}"): c
                for family, t in m.detection_trained.items() for name, c in t.comparisons.items()
                if name.split("_")[1] == training and (family, name) != ("bin", comparison)
                and c.verdict != "exploratory"}
    return secondary


# δ of the end-to-end claims (detection-trained or mix against ground-truth-trained GN), declared on
# 2026-12-25 before any `book` run of this design (issue 46), with a reason that cites no result
RATIO_DELTA = round(math.log(1.25), 4)
RATIO_DELTA_REASON = ("a quarter more F1 than the ground-truth-trained GN on the same detector boxes: a ratio, "
                      "because the end-to-end F1 is capped by what the detector finds, so one absolute δ means "
                      "different things under different detectors; a quarter, because training on detections "
                      "costs two more detectors, which a smaller gain would not repay")
DETECTORS_NOTE = ("It rests on one headline detector and one pair of fold detectors: the interval covers the "
                  "relationship runs' seeds and the test scenes, not the detectors' own training. Each fold "
                  "detector trains on half the detector's scenes; where its held-out AP is below the headline's "
                  "(the notebook shows both), the boxes the arm learns from are worse than the test boxes, which "
                  "biases the comparison against it; and the score threshold is chosen with the comparator among "
                  "the models trained on ground truth, which, if anything, favours the comparator.")


# δ of every F1 claim of notebook 03, declared on 2026-12-16 with a reason that cites no result (claims.DECLARED_WHEN)
F1_DELTA = 0.03
F1_DELTA_REASON = ("3 F1 points: about one edge decision in thirty, the smallest gain that would change the "
                   "picking order of a typical cluttered scene of 10-20 edges")

"""Notebook 03's arms compared (:data:`~thesislib.binpicking.relations.arms.ARMS`): every arm's
scores, each arm that learned from detections against its model's ground-truth-trained arm, and
the end-to-end headline of each family (the best arm chosen on validation)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ...stats import compare_f1, family_confidence
from ..relations import arms as arm_table  # read when called: the one table of arms
from ..relations.arms import Arm, arm_name

# the arm whose comparison with its ground-truth-trained arm is the claim's primary one (first family)
PRIMARY_ARM = "gn/detections"


def arm_scores(scores: list[dict]) -> dict:
    """One arm's runs (:func:`~.pipeline.run_scores` of each): validation and test F1 with the
    detector's boxes, test F1 with ground-truth boxes, and the per-scene test counts with the
    detector's boxes ``(runs, scenes, 3)``."""
    return {"val_pred_boxes": [s["pred"]["val_f1"] for s in scores], "test_pred_boxes": [s["pred"]["test_f1"] for s in scores],
            "test_gt_boxes": [s["gt"]["test_f1"] for s in scores],
            "counts_pred": np.stack([s["pred"]["counts"] for s in scores]).tolist()}


def family_arms(family: str, *runs) -> dict:
    """A family's arms, ``{arm name: arm_scores}``, in the order of
    :data:`~thesislib.binpicking.relations.arms.ARMS`, from the
    :class:`~thesislib.binpicking.pipeline.ArmRuns` ``runs`` (the main runs, those on detections):
    every arm of the table that ran on ``family``. Two sets of runs that hold the same arm (the RGB-D
    rows beside the main runs) are refused."""
    held = [name for r in runs for name in r.scores.get(family, {})]
    if len(set(held)) != len(held):
        raise ValueError(f"runs must hold each arm once; got {', '.join(held)} on {family}")
    scores = {name: s for r in runs for name, s in r.scores.get(family, {}).items()}
    return {a.name: arm_scores(scores[a.name]) for a in arm_table.ARMS if scores.get(a.name)}


def exploratory_arms(params: dict) -> tuple[str, ...]:
    """The arms of :data:`~thesislib.binpicking.relations.arms.ARMS` with fewer seeds than their
    comparisons need for a verdict (:meth:`~thesislib.binpicking.relations.arms.Arm.exploratory`):
    the mix below ``detection_runs`` seeds, any arm on detections with a single run."""
    return tuple(a.name for a in arm_table.ARMS if a.exploratory(params))


def detection_comparisons(arms: dict, effects: dict, exploratory: Sequence[str] = (), primary: bool = True,
                          confidence: float = 0.95) -> dict:
    """Each arm that learned from detections against the ground-truth-trained arm of its model,
    F1 with the detector's boxes on the test scenes, runs paired by seed and scenes paired
    (``arms``: :func:`arm_scores` by :func:`arm_name`; ``effects``: the claim's δ and Δ). With
    ``primary``, the GN's comparison is the claim's primary one (95 %); every other comparison is
    at ``confidence`` (the secondary family's Bonferroni level). The arms named in ``exploratory``
    keep their numbers but get no verdict."""
    out = {}
    for name, a in arms.items():
        row = arm_table.arm(name)
        if not row.learns_from_detections:
            continue
        key = comparison_key(row)
        counts = np.array(a["counts_pred"])
        level = 0.95 if primary and name == PRIMARY_ARM else confidence
        c = compare_f1(counts, np.array(arms[arm_name(row.model, "gt")]["counts_pred"])[:len(counts)],
                       confidence=level, **effects).as_dict()
        out[key] = c | ({"verdict": "exploratory"} if name in exploratory else {})
    return out


def comparison_key(row: Arm) -> str:
    """The key of an arm's comparison with its model's ground-truth-trained arm,
    ``"<model>_<training>_vs_gt"`` (``"gn_detections_vs_gt"``)."""
    return f"{row.model}_{row.training}_vs_gt"


def end_to_end(arms: dict, exploratory: Sequence[str], ceiling: float, detector: dict) -> dict:
    """A family's headline (``metrics["end_to_end"][family]``): ``best_arm``, the arm with the highest
    mean validation F1 with the detector's boxes among those with a verdict (never chosen on test),
    its mean test F1 with the detector's boxes and per-run values, the ground-truth-trained GN's
    mean test F1 with ground-truth boxes, the perfect module's ``ceiling`` on the same boxes, and the
    detector's ``obstructed_recall`` and ``ap50`` on the test scenes; and the two ratios the
    targets read (half the GT-box F1, 60 % of the ceiling)."""
    eligible = {arm: a for arm, a in arms.items() if arm not in exploratory}
    best = max(eligible, key=lambda arm: (np.mean(eligible[arm]["val_pred_boxes"]), arm))
    pred = float(np.mean(arms[best]["test_pred_boxes"]))
    gt = float(np.mean(arms[arm_name("gn", "gt")]["test_gt_boxes"]))
    return {"best_arm": best, "pred_box_f1": pred, "pred_box_f1_runs": list(arms[best]["test_pred_boxes"]),
            "gt_box_f1": gt, "ceiling": float(ceiling), "obstructed_recall": detector["obstructed_recall"],
            "ap50": detector["ap50"], "share_of_gt_box_f1": pred / gt if gt else None,
            "share_of_ceiling": pred / ceiling if ceiling else None}


def end_to_end_metrics(families: list[str], runs: Sequence, params: dict, effects: dict,
                       metrics: dict) -> tuple[dict, dict]:
    """Notebook 03's ``metrics["detection_trained"]`` (per family: :func:`family_arms` of the
    :class:`~thesislib.binpicking.pipeline.ArmRuns` ``runs`` and :func:`detection_comparisons`) and
    ``metrics["end_to_end"]`` (:func:`end_to_end`, from the perfect module's F1 in
    ``metrics["trivial"]`` and the detector's scores in ``metrics["detector"]``)."""
    exploratory, trained, headline = exploratory_arms(params), {}, {}
    arms = {family: family_arms(family, *runs) for family in families}
    # the first family's GN is the claim's primary comparison; the other arms with a verdict are one family
    judged = sum(arm_table.arm(name).learns_from_detections and name not in exploratory for a in arms.values() for name in a)
    level = family_confidence(max(1, judged - 1))
    for k, family in enumerate(families):
        trained[family] = {"arms": arms[family], "comparisons": detection_comparisons(
            arms[family], effects, exploratory, primary=k == 0, confidence=level)}
        headline[family] = end_to_end(arms[family], exploratory, metrics["trivial"][family]["pred"]["oracle"]["f1"],
                                      metrics["detector"]["rgb"][family])
    return trained, headline

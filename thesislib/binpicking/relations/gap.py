"""Where the graph network's F1 goes between ground-truth boxes and the detector's (notebook 03):
the box sets of each step from one to the other, the F1 of a run at each step, each step against
the one before, what a module that transferred perfectly would keep, and how the detector's
unassigned boxes lie."""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np
import torch
from torchvision.ops import box_iou

from ...graphs.metrics import assign_vertices
from ...stats import compare_f1, f1_from_counts, family_confidence
from .training import choose_threshold, edge_probabilities, scene_counts, threshold_edges


# where the GN's F1 goes between ground-truth boxes and the detector's, one change at a time
GAP_STEPS = ("gt", "misses_removed", "found_objects", "found_detections", "detections")


GAP_STEP_NAMES = {"gt": "ground-truth boxes (every object)",
                  "misses_removed": "the same edges, those of objects the detector missed removed",
                  "found_objects": "predicted again on the ground-truth boxes of the objects found",
                  "found_detections": "predicted on the detector's boxes assigned to an object",
                  "detections": "predicted on every kept detector box (the headline)"}


def _assignment(record) -> tuple[np.ndarray, np.ndarray]:
    return assign_vertices(record.boxes.numpy(), np.asarray(record.pred_boxes, np.float32).reshape(-1, 4))


def gap_records(records, step: str) -> list:
    """``records`` with their detector boxes replaced by the box set of a step of
    :data:`GAP_STEPS` (the thesis's one-to-one IoU >= 0.5 assignment decides what is found):
    ``found_objects``, the ground-truth boxes of the objects assigned a detection;
    ``found_detections``, the detections assigned an object; ``detections`` (and the others),
    unchanged. Every step is scored against all true edges, so an edge of a missed object stays a
    false negative (types 2-4) throughout."""
    if step not in GAP_STEPS:
        raise ValueError(f"step must be one of {', '.join(GAP_STEPS)}; got {step!r}")
    if step not in ("found_objects", "found_detections"):
        return list(records)
    out = []
    for r in records:
        gt_to_pred, pred_to_gt = _assignment(r)
        boxes = r.boxes.numpy()[gt_to_pred >= 0] if step == "found_objects" else \
            np.asarray(r.pred_boxes, np.float32).reshape(-1, 4)[pred_to_gt >= 0]
        out.append(replace(r, pred_boxes=boxes))
    return out


def misses_removed(record, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs scored on ``record``'s ground-truth boxes, renumbered as boxes of
    ``gap_records([record], "found_objects")``: ``(kept, renumbered)``, the mask of the pairs whose
    two objects the detector found and those pairs in the new numbering (what the detector's misses
    cost by themselves)."""
    gt_to_pred, _ = _assignment(record)
    found = np.flatnonzero(gt_to_pred >= 0)
    index = np.full(len(gt_to_pred), -1, np.int64)
    index[found] = np.arange(len(found))
    pairs = index[np.asarray(pairs, np.int64).reshape(-1, 2)] if len(gt_to_pred) else np.zeros((0, 2), np.int64)
    kept = (pairs >= 0).all(1)
    return kept, pairs[kept]


def _step_probabilities(model, records, image_size: int, step: str) -> tuple[list, list]:
    """The records a step is scored on, and the model's pairs and probabilities on them: for
    ``misses_removed`` those predicted on the ground-truth boxes, the pairs with a missed object
    dropped (so that its threshold is chosen on validation by the same rule as every other step's)."""
    if step != "misses_removed":
        records = gap_records(records, step)
        return records, edge_probabilities(model, records, image_size, "gt" if step == "gt" else "pred")
    probabilities = []
    for r, (pairs, p) in zip(records, edge_probabilities(model, records, image_size, "gt")):
        kept, renumbered = misses_removed(r, pairs)
        probabilities.append((renumbered, p[kept]))
    return gap_records(records, "found_objects"), probabilities


def _step_counts(model, val, test, image_size: int, step: str) -> np.ndarray:
    """Per-scene test ``(tp, fp, fn)`` of one step, its edge threshold chosen on ``val`` by the
    same rule as the runs' (:func:`choose_threshold`)."""
    boxes = "gt" if step == "gt" else "pred"
    threshold, _ = choose_threshold(*_step_probabilities(model, val, image_size, step), boxes)
    test, probabilities = _step_probabilities(model, test, image_size, step)
    return scene_counts(test, threshold_edges(probabilities, threshold), boxes)


def transfer_share(counts_gt: np.ndarray, found_share: float) -> dict:
    """What a module that transfers perfectly to the detector's boxes keeps of the ceiling, from
    its precision P and recall R with ground-truth boxes (``counts_gt``: ``(runs, scenes, 3)``,
    pooled) and the share s of true edges whose two objects the detector finds: if its errors fall
    alike on found and missed objects, it keeps s·R recall at precision P, an F1 of
    2sR / (1 + sR/P), while the perfect module's is 2s / (1 + s); their ratio, R(1 + s) / (1 + sR/P),
    is the module's F1 itself when P = R."""
    tp, fp, fn = np.asarray(counts_gt).reshape(-1, 3).sum(0)
    p, r, s = tp / max(1, tp + fp), tp / max(1, tp + fn), float(found_share)
    f1 = 2 * s * r / (1 + s * r / p) if p > 0 else 0.0
    return {"precision": float(p), "recall": float(r), "found_share": s, "f1": float(f1),
            "share_of_ceiling": float(r * (1 + s) / (1 + s * r / p)) if p > 0 else 0.0}


def gap_steps(runs: Sequence, val, test, image_size: int, effects: dict, found_share: float) -> dict:
    """A model's test F1 at each of :data:`GAP_STEPS` for every run of ``runs`` (one per seed:
    ``(model, scores)`` with the run's :func:`~.pipeline.run_scores`, whose counts with both kinds
    of box are the first and last steps, so that only the three between are predicted here), each
    step against the one before it (``compare_f1``, runs paired by seed and scenes paired;
    ``effects``: δ; the four comparisons, a diagnostic decided after the runs, are one Bonferroni
    family), and :func:`transfer_share` from the runs' ground-truth-box counts and ``found_share``
    (the perfect module's recall on the same boxes): ``{"steps": {step: {"f1", "f1_runs"}},
    "comparisons": {step: Comparison dict}, "transfer": ...}``. The losses depend on the order
    of the steps, which is the order of :data:`GAP_STEPS`."""
    def counts(model, scores, step):
        if step in ("gt", "detections"):
            return np.asarray(scores["gt" if step == "gt" else "pred"]["counts"])
        return _step_counts(model, val, test, image_size, step)
    counts = {step: np.stack([counts(m, s, step) for m, s in runs]) for step in GAP_STEPS}
    f1 = {step: [float(v) for v in f1_from_counts(c)] for step, c in counts.items()}
    level = family_confidence(len(GAP_STEPS) - 1)
    return {"steps": {step: {"f1": float(np.mean(v)), "f1_runs": v} for step, v in f1.items()},
            "comparisons": {step: compare_f1(counts[before], counts[step], confidence=level, **effects).as_dict()
                            for before, step in zip(GAP_STEPS, GAP_STEPS[1:])},
            "transfer": transfer_share(counts["gt"], found_share)}


# how a kept box that the assignment gives to no object lies on its nearest object
UNASSIGNED_KINDS = ("loose", "stray_on_missed", "duplicate", "part_of_found")


UNASSIGNED_NAMES = {"loose": "on an object found by no other box, IoU 0.4–0.5 (a loose box of it)",
                    "stray_on_missed": "on an object found by no other box, IoU below 0.4",
                    "duplicate": "on an object another box found, IoU 0.5 or more (a duplicate)",
                    "part_of_found": "on an object another box found, IoU below 0.5 (a part of it, or a fragment)"}


def unassigned_detections(records) -> dict:
    """The kept detections that the assignment gives to no object: how many of all kept boxes, and
    of those how many of each of :data:`UNASSIGNED_KINDS`, by their best IoU with an object and
    whether that object has an assigned box of its own (the kinds add up to ``unassigned``)."""
    kinds, kept = dict.fromkeys(UNASSIGNED_KINDS, 0), 0
    for r in records:
        gt_to_pred, pred_to_gt = _assignment(r)
        kept += len(pred_to_gt)
        if not len(pred_to_gt):
            continue
        iou = (box_iou(r.boxes, torch.as_tensor(np.asarray(r.pred_boxes, np.float32).reshape(-1, 4))).numpy()
               if len(gt_to_pred) else np.zeros((0, len(pred_to_gt))))
        for j in np.flatnonzero(pred_to_gt < 0):
            i = int(np.argmax(iou[:, j])) if len(iou) else -1
            best, missed = (float(iou[i, j]), gt_to_pred[i] < 0) if i >= 0 else (0.0, True)
            kinds["loose" if missed and best >= 0.4 else "stray_on_missed" if missed else
                  "duplicate" if best >= 0.5 else "part_of_found"] += 1
    return {"kept": kept, "unassigned": sum(kinds.values()), **kinds}


def gap_analysis(main, trained, records, params, effects: dict, trivial: dict, device) -> dict:
    """``metrics["gap_steps"]``: per family and GN arm, :func:`gap_steps` of every run of the GN
    trained on ground truth and, when all its ``detection_runs`` seeds ran, of the GN trained on
    detections (``main``, ``trained``: :class:`~thesislib.binpicking.pipeline.ArmRuns`; each run's
    own scores are the first and last steps), with ``found_share`` the perfect module's recall on the
    detector's boxes (``trivial``: ``metrics["trivial"]``)."""
    out = {}
    for family in main.scores:
        runs = {"gn/gt": main}
        if params["detection_runs"] and len(trained.scores.get(family, {}).get("gn/detections", [])) == \
                params["detection_runs"]:
            runs["gn/detections"] = trained
        rec, found = records[family], trivial[family]["pred"]["oracle"]["recall"]
        out[family] = {arm: gap_steps([(r.model(family, arm, device, k), s) for k, s in enumerate(r.scores[family][arm])],
                                      rec["val"], rec["test"], params["image_size"], effects, found)
                       for arm, r in runs.items()}
    return out

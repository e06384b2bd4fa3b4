"""What notebook 03 reports, computed from its jobs' outputs (:mod:`thesislib.binpicking.pipeline`):
the data and the detector's scores, each run's metrics, the comparisons through
:mod:`thesislib.stats`, the arms trained on detections and where the end-to-end F1 goes, the
ablation, the hard cases, the lift label and the prediction times, with the tables and figures
the notebook shows. The notebook holds the narrative, the calls and the displays."""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np
import torch
from torchvision.ops import box_iou

from ..graphs.metrics import assign_vertices
from ..stats import compare, compare_f1, f1_from_counts, family_confidence
from .detection.detector import average_precision, drop_ignored, feature_maps
from .relations.experiment import ABLATION, CURVE_SETS, FACTORS, MODEL_KINDS, ablation_key, arm_name, main_effects
from .relations.models import ordered_pairs
from .summaries import ALL_PAIRS
from .relations.training import (ceiling_counts, choose_threshold, difficulty_scores, edge_probabilities,
                                 fit_power_law, make_records, oracle_edges, predict_edges, scene_counts, score,
                                 threshold_edges, time_prediction)

BOX_KINDS = ("pred", "gt")
MODEL_NAMES = {"gn": "GN", "baseline": "baseline"}
TAGS = ("cycles", "occluded_boundary", "small_overlap", "related")


def data_summary(family: dict, seconds: float) -> dict:
    """A family's splits, objects and edges per scene and the share of ordered pairs that are edges."""
    n_obj = np.array([len(l["boxes"]) for l in family["labels"]])
    n_edges = np.array([len(l["edges"]) for l in family["labels"]])
    return {"train_scenes": family["train"].stop, "val_scenes": family["val"].stop - family["val"].start,
            "test_scenes": len(family["labels"]) - family["test"].start,
            "objects_per_scene": float(n_obj.mean()), "edges_per_scene": float(n_edges.mean()),
            "edge_density": float(n_edges.sum() / max(1, (n_obj * (n_obj - 1)).sum())), "seconds": round(seconds, 1),
            "skipped_images": [i for i, _ in family["skipped"]]}


def detector_scores(records: dict, threshold: float, fragments: Sequence[np.ndarray] | None) -> dict:
    """The detector on a family's test scenes (``records`` of :func:`~.pipeline.records_of`): AP at
    IoU 0.5, the recall of all its detections and of the boxes kept from ``threshold``, boxes kept
    and objects per image, and, where the test scenes' ``fragments`` are known, the AP without them."""
    labels = records["labels"][records["slices"]["test"]]
    found = records["detections"]["test"]
    truth = [l["boxes"] for l in labels]
    ap = average_precision(truth, found)
    kept = [(b[s >= threshold], s[s >= threshold]) for b, s in found]
    out = {"ap50": ap["ap"], "recall_all": ap["recall"], "recall_kept": average_precision(truth, kept)["recall"],
           "kept_per_image": float(np.mean([len(b) for b, _ in kept])),
           "objects_per_image": float(np.mean([len(b) for b in truth])),
           **obstructed_recall(labels, [b for b, _ in kept])}
    if fragments is not None:  # the same detections scored without the fragments (neither found nor missed)
        out["ap50_without_fragments"] = average_precision(
            [b[~f] for b, f in zip(truth, fragments)],
            [drop_ignored(b, s, t, f) for (b, s), t, f in zip(found, truth, fragments)])["ap"]
    return out


def obstructed_recall(labels: Sequence[dict], kept: Sequence[np.ndarray]) -> dict:
    """``obstructed_recall``: the share of obstructed objects (the head of at least one true edge:
    the objects a picking cell must clear something from first) that the thesis's metric assigns a
    kept box (one-to-one, IoU >= 0.5); ``obstructed_objects``, their number; ``recall_assigned``,
    the same share over all objects."""
    found = obstructed = hit = everything = 0
    for label, boxes in zip(labels, kept):
        gt_to_pred, _ = assign_vertices(label["boxes"], boxes)
        heads = np.unique(np.asarray(label["edges"], np.int64).reshape(-1, 2)[:, 1])
        found, everything = found + int((gt_to_pred >= 0).sum()), everything + len(gt_to_pred)
        obstructed, hit = obstructed + len(heads), hit + int((gt_to_pred[heads] >= 0).sum())
    return {"obstructed_recall": hit / obstructed if obstructed else None, "obstructed_objects": obstructed,
            "recall_assigned": found / everything if everything else None}


def visibility_bins(image_size: int) -> np.ndarray:
    """Edges of the visible-pixel bins (scaled from 256 x 256), the first from 0."""
    edges = np.array([30, 100, 250, 500, 1000, 2000, 10 ** 6]) * (image_size / 256) ** 2
    edges[0] = 0.0  # every object, whatever the simulator's own lower bound
    return edges


def recall_by_visibility(records: dict, edges: np.ndarray) -> dict:
    """The share of a family's validation objects found by a kept box (IoU >= 0.5), per bin of
    visible pixels (``edges``), and the objects per bin."""
    labels = records["labels"][records["slices"]["val"]]
    vis, hit = [], []
    for r, l in zip(records["val"], labels):
        vis.append(l["visible_pixels"])
        iou = box_iou(r.boxes, torch.as_tensor(r.pred_boxes)) if len(r.pred_boxes) else torch.zeros(len(r.boxes), 0)
        hit.append((iou.amax(1) >= 0.5).numpy() if iou.shape[1] else np.zeros(len(r.boxes), bool))
    vis, hit = np.concatenate(vis), np.concatenate(hit)
    index = np.digitize(vis, edges) - 1
    bins = len(edges) - 1
    return {"recall": [float(hit[index == b].mean()) if (index == b).any() else None for b in range(bins)],
            "objects": np.bincount(index, minlength=bins)[:bins].tolist()}


def run_metrics(scores: dict[str, list[dict]], outputs: dict[str, list[dict]], fragments: bool) -> dict:
    """Per model kind, every run's numbers from its :func:`~.pipeline.relation_job` ``outputs`` and
    ``scores`` (:func:`~.pipeline.run_scores`): the ``f1`` lists (final curve values, test F1 and
    thresholds for both box kinds, test AP, F1 without fragments), ``test_counts``, ``curves``
    and ``seconds``."""
    f1 = {kind: {**{s: [o["final"][s] for o in outputs[kind]] for s in CURVE_SETS},
                 **{f"test_{b}_boxes": [s[b]["test_f1"] for s in scores[kind]] for b in BOX_KINDS},
                 **{f"threshold_{b}_boxes": [s[b]["threshold"] for s in scores[kind]] for b in BOX_KINDS},
                 "test_ap_gt_boxes": [s["gt"]["test_ap"] for s in scores[kind]],
                 "test_pred_boxes_no_fragments": [s["pred_no_fragments"]["test_f1"] for s in scores[kind]]
                 if fragments else None} for kind in scores}
    return {"f1": f1,
            "test_counts": {kind: {b: np.stack([s[b]["counts"] for s in scores[kind]]).tolist() for b in BOX_KINDS}
                            for kind in scores},
            "curves": {kind: [o["curves"] for o in outputs[kind]] for kind in scores},
            "seconds": {kind: [round(o["seconds"], 1) for o in outputs[kind]] for kind in scores}}


def family_comparisons(test_counts: dict, f1: dict, test_records, gn_effects: dict, ceiling_effects: dict) -> dict:
    """A family's comparisons on its test scenes (runs paired by seed, scenes paired): GN against
    the baseline with each kind of box (``gn_effects``: the claim's δ and the thesis's effect), the
    perfect relationship module against the GN on the detector's boxes (``ceiling_effects``), the
    GN with ground-truth against detector boxes, and GN against baseline in AP (``None`` when the
    test scenes hold no edge)."""
    counts = {kind: {b: np.array(test_counts[kind][b]) for b in BOX_KINDS} for kind in test_counts}
    runs = len(counts["gn"]["pred"])
    ceiling = np.repeat(ceiling_counts(test_records)[None], runs, axis=0)  # one rule, repeated
    ap = f1["gn"]["test_ap_gt_boxes"], f1["baseline"]["test_ap_gt_boxes"]
    return {"f1_pred_boxes": compare_f1(counts["gn"]["pred"], counts["baseline"]["pred"], **gn_effects).as_dict(),
            "f1_gt_boxes": compare_f1(counts["gn"]["gt"], counts["baseline"]["gt"], **gn_effects).as_dict(),
            "ceiling_vs_gn_pred_boxes": compare_f1(ceiling, counts["gn"]["pred"], **ceiling_effects).as_dict(),
            "gn_gt_vs_pred_boxes": compare_f1(counts["gn"]["gt"], counts["gn"]["pred"]).as_dict(),
            "ap_gt_boxes": compare(*ap).as_dict() if None not in ap[0] else None}


def rgbd_metrics(scores: list[dict], outputs: list[dict], rgb_counts: dict) -> dict:
    """One model's RGB-D runs beside the RGB runs of the same seeds (``rgb_counts``, per box kind):
    test F1 with both kinds of box, seconds and RGB-D − RGB, exploratory (one detector per input:
    its training variance is in no interval)."""
    n = len(scores)
    effect = {b: compare_f1(np.stack([s[b]["counts"] for s in scores]), np.array(rgb_counts[b])[:n]).as_dict()
              for b in BOX_KINDS}
    for b in effect:
        effect[b]["verdict"] = "exploratory"
    return {"test_pred_boxes": [s["pred"]["test_f1"] for s in scores],
            "test_gt_boxes": [s["gt"]["test_f1"] for s in scores],
            "seconds": [round(o["seconds"], 1) for o in outputs], "rgbd_minus_rgb": effect}


def arm_scores(scores: list[dict]) -> dict:
    """One arm's runs (:func:`~.pipeline.run_scores` of each): validation and test F1 with the
    detector's boxes, test F1 with ground-truth boxes, and the per-scene test counts with the
    detector's boxes ``(runs, scenes, 3)``."""
    return {"val_pred_boxes": [s["pred"]["val_f1"] for s in scores], "test_pred_boxes": [s["pred"]["test_f1"] for s in scores],
            "test_gt_boxes": [s["gt"]["test_f1"] for s in scores],
            "counts_pred": np.stack([s["pred"]["counts"] for s in scores]).tolist()}


def family_arms(family: str, main_scores: dict, detection_scores: dict, runs: int) -> dict:
    """A family's arms, ``{arm: arm_scores}``: the ground-truth-trained main runs (``main_scores``,
    by ``(family, kind, k)``, ``runs`` of each) and the runs of
    :func:`~.pipeline.detection_runs` (``detection_scores``, by ``(family, arm, k)``)."""
    arms = {arm_name(kind, "gt"): arm_scores([main_scores[(family, kind, k)] for k in range(runs)])
            for kind in MODEL_KINDS}
    names = sorted({arm for f, arm, _ in detection_scores if f == family})
    for arm in names:
        arms[arm] = arm_scores([s for (f, a, _), s in sorted(detection_scores.items()) if (f, a) == (family, arm)])
    return arms


def exploratory_arms(params: dict) -> tuple[str, ...]:
    """The arms with fewer runs than the ground-truth-trained ones' pairing allows a verdict on: the
    mix below ``detection_runs`` seeds, any arm with a single run."""
    out = [arm_name("gn", "mix")] if params["mix_runs"] < max(2, params["detection_runs"]) else []
    return tuple(out + ([arm_name(k, "detections") for k in MODEL_KINDS] if params["detection_runs"] < 2 else []))


def detection_comparisons(arms: dict, effects: dict, exploratory: Sequence[str] = (), primary: bool = True,
                          confidence: float = 0.95) -> dict:
    """Each arm that learned from detections against the ground-truth-trained arm of its model,
    F1 with the detector's boxes on the test scenes, runs paired by seed and scenes paired
    (``arms``: :func:`arm_scores` by :func:`arm_name`; ``effects``: the claim's δ and Δ). With
    ``primary``, the GN's comparison is the claim's primary one (95 %); every other comparison is
    at ``confidence`` (the secondary family's Bonferroni level). The arms named in ``exploratory``
    keep their numbers but get no verdict."""
    out = {}
    for arm, a in arms.items():
        kind, training = arm.split("/")
        if training == "gt":
            continue
        name = f"{kind}_{training}_vs_gt"
        counts = np.array(a["counts_pred"])
        level = 0.95 if primary and name == "gn_detections_vs_gt" else confidence
        c = compare_f1(counts, np.array(arms[arm_name(kind, "gt")]["counts_pred"])[:len(counts)], confidence=level,
                       **effects).as_dict()
        out[name] = c | ({"verdict": "exploratory"} if arm in exploratory else {})
    return out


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


def end_to_end_metrics(families: list[str], main_scores: dict, detection_scores: dict, params: dict, effects: dict,
                       metrics: dict) -> tuple[dict, dict]:
    """Notebook 03's ``metrics["detection_trained"]`` (per family: :func:`family_arms` and
    :func:`detection_comparisons`) and ``metrics["end_to_end"]`` (:func:`end_to_end`, from the
    perfect module's F1 in ``metrics["trivial"]`` and the detector's scores in ``metrics["detector"]``)."""
    exploratory, trained, headline = exploratory_arms(params), {}, {}
    arms = {family: family_arms(family, main_scores, detection_scores, params["runs"]) for family in families}
    # the first family's GN is the claim's primary comparison; the other arms with a verdict are one family
    judged = sum(name.split("/")[1] != "gt" and name not in exploratory for a in arms.values() for name in a)
    level = family_confidence(max(1, judged - 1))
    for k, family in enumerate(families):
        trained[family] = {"arms": arms[family], "comparisons": detection_comparisons(
            arms[family], effects, exploratory, primary=k == 0, confidence=level)}
        headline[family] = end_to_end(arms[family], exploratory, metrics["trivial"][family]["pred"]["oracle"]["f1"],
                                      metrics["detector"]["rgb"][family])
    return trained, headline


def error_types(models: dict, records, image_size: int) -> dict:
    """Where the edges go wrong on the detector's boxes (``records``: test scenes), for each
    ``{name: (model, threshold)}`` and for the perfect module: true positives, and the false
    negatives and positives of each of the thesis's four types (1: both endpoints assigned, the edge
    classifier erred; 2-4: an endpoint missed by the detector, or for a false positive a box
    assigned to no object)."""
    predicted = {name: predict_edges(model, records, image_size, "pred", t) for name, (model, t) in models.items()}
    predicted["perfect module"] = [oracle_edges(r) for r in records]
    out = {}
    for name, edges in predicted.items():
        c = score(records, edges, "pred")["thesis"]
        out[name] = {"tp": c["tp"], "fn": {str(k): v for k, v in c["fn"].items()},
                     "fp": {str(k): v for k, v in c["fp"].items()}}
    return out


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


ABLATION_VARIANTS = tuple((v, None) for v in ABLATION) + ((("union", True, True), "all"),)


def ablation_name(variant: tuple, pair_set: str | None) -> str:
    return ablation_key(*variant) + (" (all pairs)" if pair_set == "all" else "")


def ablation_metrics(scores: dict, outputs: dict, runs: int) -> tuple[dict, dict]:
    """The ablation's rows, ``{name: {val/test F1, test AP, seconds per run}}``, and the per-scene
    ground-truth-box counts ``{name: (runs, scenes, 3)}``, from ``{(variant, pair_set, k): ...}``."""
    rows, counts = {}, {}
    for variant, pair_set in ABLATION_VARIANTS:
        name = ablation_name(variant, pair_set)
        s = [scores[(variant, pair_set, k)]["gt"] for k in range(runs)]
        counts[name] = np.stack([x["counts"] for x in s])
        rows[name] = {"val_gt_boxes": [x["val_f1"] for x in s], "test_gt_boxes": [x["test_f1"] for x in s],
                      "test_ap_gt_boxes": [x["test_ap"] for x in s],
                      "seconds": [round(outputs[(variant, pair_set, k)]["seconds"], 1) for k in range(runs)]}
    return rows, counts


def ablation_effects(counts: dict) -> dict:
    """The three main effects (one family: Bonferroni) and the union box on all pairs against the
    union box on the B∩m pairs (95 %)."""
    effects = {name: c.as_dict() for name, c in
               main_effects(counts, confidence=family_confidence(len(FACTORS))).items()}
    effects[ALL_PAIRS] = compare_f1(counts["B∪+emb+mp (all pairs)"],
                                                                   counts["B∪+emb+mp"]).as_dict()
    return effects


def metric_comparison(model, test, image_size: int, threshold: float, boxes: str) -> dict:
    """The thesis's typed scores and VMRN's triplet scores of one model's test predictions."""
    return score(test, predict_edges(model, test, image_size, boxes, threshold), boxes)


def typed_share(errors: dict) -> float:
    """The share of false positives (or negatives) of types 2–4: a box without a match."""
    return sum(errors[t] for t in (2, 3, 4)) / max(1, sum(errors.values()))


def difficulty(models: dict, test, image_size: int, thresholds: dict) -> dict:
    """Per tag of :data:`TAGS` and predictor (each model at its threshold, and all-positive): the
    scores on the object pairs of tagged edges (ground-truth boxes)."""
    predictions = {kind: predict_edges(models[kind], test, image_size, "gt", thresholds[kind]) for kind in models}
    predictions["all_positive"] = [ordered_pairs(len(r.boxes)).numpy() for r in test]
    scored = {kind: difficulty_scores(test, p) for kind, p in predictions.items()}
    return {t: {kind: scored[kind][t] for kind in scored} for t in TAGS}


def physical_scores(detector, models: dict, images, labels, image_size: int, thresholds: dict) -> dict:
    """Both models (ground-truth boxes, their thresholds) against the occlusion and the lift label
    of held-out scenes labelled by lifting each object."""
    phys = make_records(feature_maps(detector, images, dtype=torch.float16), labels)
    out = {"scenes": len(phys), "lift_edges": int(sum(len(r.physical_edges) for r in phys)),
           "occlusion_edges": int(sum(len(r.edges) for r in phys))}
    for kind, model in models.items():
        predicted = predict_edges(model, phys, image_size, "gt", thresholds[kind])
        for label in ("occlusion", "physical"):
            s = score(phys, predicted, "gt", labels=label)["thesis"]
            out[f"{kind}_{label}"] = {k: s[k] for k in ("precision", "recall", "f1")}
    return out


def prediction_times(detector, models: dict, scenes, image_size: int) -> dict:
    """One forward pass of each model timed on each of ``scenes`` (simulated, ground-truth boxes),
    the pairs it scores, and power laws in the visible objects fitted from 8 objects on (or from
    all counts when fewer than two are that large)."""
    timing = {"objects": [], "pairs": {k: [] for k in models}, "seconds": {k: [] for k in models}}
    for scene in scenes:
        image = torch.from_numpy(scene.rgb).permute(2, 0, 1).float()[None] / 255.0
        features = feature_maps(detector, image, dtype=torch.float16)[0]
        boxes = torch.as_tensor(scene.boxes)
        timing["objects"].append(len(boxes))
        for kind, model in models.items():
            timing["pairs"][kind].append(len(model.candidate_pairs(boxes, image_size)))
            timing["seconds"][kind].append(time_prediction(model, features, boxes, image_size))
    n = timing["objects"]
    large = [k for k, x in enumerate(n) if x >= 8]
    points = large if len({n[k] for k in large}) >= 2 else list(range(len(n)))
    timing["fit_from_objects"] = min(n[k] for k in points)
    can_fit = len({n[k] for k in points}) >= 2
    fit = lambda values: fit_power_law([n[k] for k in points], [values[k] for k in points]) if can_fit else None
    timing["fit"] = {kind: fit(timing["seconds"][kind]) for kind in models}
    timing["pairs_fit"] = {kind: fit([max(1, p) for p in timing["pairs"][kind]]) for kind in models}
    return timing




# ----------------------------------------------------------------------------------- the tables

def _md(header: list[str], rows: list[list]) -> str:
    from ..style import markdown_table

    return markdown_table(header, rows)


def input_name(variant: str) -> str:
    """``"RGB"`` or ``"RGB-D"``."""
    return variant.upper().replace("RGBD", "RGB-D")


def detector_table(detectors: dict, families: list[str], device) -> str:
    """Each detector's scores on each family's test scenes (``metrics["detector"]``)."""
    cell = lambda m, k: f"{m[k]:.3f}" if m.get(k) is not None else "—"
    return _md(["family", "input", f"training time ({device}, both families)", "AP at IoU 0.5 (test)",
                "AP without fragments", "recall (all detections)", "recall (kept boxes)",
                "recall of obstructed objects (kept boxes)", "boxes kept per image", "objects per image"],
               [[f, input_name(v), f"{info['seconds']:.0f} s", cell(m, "ap50"), cell(m, "ap50_without_fragments"),
                 cell(m, "recall_all"), cell(m, "recall_kept"), cell(m, "obstructed_recall"),
                 f"{m['kept_per_image']:.1f}", f"{m['objects_per_image']:.1f}"]
                for f in families for v, info in detectors.items() for m in [info[f]]])


def detector_line(variant: str, info: dict, iterations: int, given: bool) -> str:
    """How a detector was trained and where its score threshold comes from."""
    chosen = info["held_out_box_f1"]
    source = (" (given)" if given else
              f" (box F1 {chosen['f1']:.3f} on {info['held_out_scenes']} held-out training scenes)" if chosen
              else " (no held-out training scene holds an object: 0.5)")
    mean_ap = lambda ap: np.mean([v for v in ap.values() if v is not None and np.isfinite(v)] or [np.nan])
    nms = info.get("nms_ap") and ", ".join(f"{n}: {mean_ap(ap):.3f}" for n, ap in info["nms_ap"].items())
    return (f"{variant} detector: {iterations} iterations, {info['seconds']:.0f} s of training on {info['device']}"
            + (" (read from its cache)" if info["cached"] else "") + f"; NMS at IoU {info.get('nms', 0.5):g}"
            + (f" (mean held-out AP by NMS IoU, {nms})" if nms else " (given)")
            + f"; score threshold {info['score_threshold']:g}" + source)


def fold_line(name: str, info: dict, headline: dict) -> str:
    """A cross-fitting detector beside the headline one: its training scenes and iterations, and
    both detectors' AP on the held-out training scenes (what tells the folds' boxes from the boxes
    the modules meet at test time)."""
    return (f"{name}: {info['training_scenes']} training scenes (the headline detector: {headline['training_scenes']}), "
            f"{info['iterations']} iterations, {info['seconds']:.0f} s" + (" (read from its cache)" if info["cached"] else "")
            + f"; held-out AP {info['held_out_ap']:.3f} (headline {headline['held_out_ap']:.3f}), NMS {info['nms']:g}, "
            f"score threshold {info['score_threshold']:g}")


def runs_table(metrics: dict, families: list[str], fragments: bool, rgbd_runs: int) -> str:
    """Both models' F1 per run (range over runs), with the RGB-D rows and the all-positive predictor."""
    from ..style import span

    rows = []
    for family in families:
        for kind in MODEL_KINDS:
            f = metrics["f1"][family][kind]
            rows.append([family, MODEL_NAMES[kind], span(f["train"]), span(f["test_pred_boxes"]),
                         span(f["test_pred_boxes_no_fragments"]) if fragments else "—", span(f["test_gt_boxes"]),
                         span(f["test_ap_gt_boxes"]), f"{np.mean(metrics['seconds'][family][kind]):.0f} s",
                         f"{metrics['parameters'][kind]:,}"])
        for kind, f in metrics["rgbd"].get(family, {}).items():
            rows.append([family, f"{MODEL_NAMES[kind]}, RGB-D ({rgbd_runs} run(s), exploratory)", "—",
                         span(f["test_pred_boxes"]), "—", span(f["test_gt_boxes"]), "—",
                         f"{np.mean(f['seconds']):.0f} s", f"{metrics['parameters'][kind]:,}"])
        t = metrics["trivial"][family]
        rows.append([family, "all-positive", "—", f"{t['pred']['all_positive']['f1']:.3f}", "—",
                     f"{t['gt']['all_positive']['f1']:.3f}", "—", "—", "—"])
    return _md(["family", "model", "training F1 (0.5)", "test F1 (pred. boxes)", "test F1 (pred. boxes, without "
                "fragments)", "test F1 (GT boxes)", "test AP (GT boxes)", "training time per run", "parameters"], rows)


COMPARISON_NAMES = {"f1_pred_boxes": "GN − baseline: F1, detector's boxes",
                    "f1_gt_boxes": "GN − baseline: F1, ground-truth boxes",
                    "ap_gt_boxes": "GN − baseline: AP, ground-truth boxes (interval over seeds only)",
                    "gn_gt_vs_pred_boxes": "GN: F1 with ground-truth boxes − with the detector's",
                    "ceiling_vs_gn_pred_boxes": "perfect module − GN: F1, detector's boxes"}


def detection_table(trained: dict, families: list[str]) -> str:
    """Every arm's F1 (means over runs) and each detection-trained arm against its model's
    ground-truth-trained arm (``metrics["detection_trained"]``)."""
    rows = []
    for family in families:
        arms, comparisons = trained[family]["arms"], trained[family]["comparisons"]
        for arm, a in arms.items():
            kind, training = arm.split("/")
            c = comparisons.get(f"{kind}_{training}_vs_gt")
            rows.append([family, arm, len(a["test_pred_boxes"]), f"{np.mean(a['val_pred_boxes']):.3f}",
                         f"{np.mean(a['test_pred_boxes']):.3f}", f"{np.mean(a['test_gt_boxes']):.3f}",
                         "—" if c is None else f"{c['effect']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}]: {c['verdict']}"])
    return _md(["family", "arm (model/training boxes)", "runs", "validation F1 (pred. boxes)", "test F1 (pred. boxes)",
                "test F1 (GT boxes)", "− ground-truth-trained, test F1 (pred. boxes)"], rows)


def error_table(errors: dict) -> str:
    """The error types of :func:`error_types` per family and arm, with the perfect module's."""
    rows = []
    for family, arms in errors.items():
        for arm, e in arms.items():
            fn, fp = e["fn"], e["fp"]
            rows.append([family, arm, e["tp"], fn["1"], sum(fn[k] for k in ("2", "3", "4")), fn["3"] + fn["4"],
                         fp["1"], sum(fp[k] for k in ("2", "3", "4"))])
    return _md(["family", "predictor", "TP", "FN, both objects found", "FN, an object missed", "of which the "
                "obstructed one (types 3, 4)", "FP, both boxes assigned", "FP, a box assigned to no object"], rows)


def gap_table(gap: dict, ceilings: dict) -> str:
    """Each family's and arm's :func:`gap_steps`: the step, its mean test F1 (lowest and highest
    run), its share of the ground-truth-box F1 and of the perfect module's ceiling on the detector's
    boxes (``ceilings``, by family; not for the first row, on other boxes), and the F1 it loses
    from the step before, with the interval and verdict."""
    rows = []
    for family, arms in gap.items():
        for arm, g in arms.items():
            gt, ceiling = g["steps"]["gt"]["f1"], ceilings[family]
            for step, s in g["steps"].items():
                c = g["comparisons"].get(step)
                rows.append([family, arm, GAP_STEP_NAMES[step],
                             f"{s['f1']:.3f} ({min(s['f1_runs']):.3f}–{max(s['f1_runs']):.3f})",
                             f"{s['f1'] / gt:.0%}" if gt else "—",
                             f"{s['f1'] / ceiling:.0%}" if ceiling and step != "gt" else "—",
                             "—" if c is None else f"{c['effect']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}]: {c['verdict']}"])
    return _md(["family", "arm", "boxes", "test F1 (runs' range)", "of the arm's GT-box F1", "of ceiling",
                "F1 lost from the row above (verdict: agrees = a loss)"], rows)


def transfer_table(gap: dict, ceilings: dict) -> str:
    """Per family and arm, :func:`transfer_share` (the formula's F1 after the misses and its share of
    the ceiling) beside the measured ones (``ceilings``: the perfect module's F1, by family)."""
    rows = []
    for family, arms in gap.items():
        for arm, g in arms.items():
            t, measured = g["transfer"], g["steps"]["misses_removed"]["f1"]
            rows.append([family, arm, f"{t['precision']:.2f}", f"{t['recall']:.2f}", f"{t['found_share']:.2f}",
                         f"{t['f1']:.3f}", f"{measured:.3f}", f"{t['share_of_ceiling']:.0%}",
                         f"{measured / ceilings[family]:.0%}" if ceilings[family] else "—"])
    return _md(["family", "arm", "P (GT boxes)", "R (GT boxes)", "s (edges whose objects are both found)",
                "F1 after the misses: formula", "measured", "share of the ceiling: formula", "measured"], rows)


def unassigned_table(unassigned: dict) -> str:
    """:func:`unassigned_detections` per family: kept boxes, those assigned to no object, and how
    each of those lies on its nearest object."""
    return _md(["family", "kept boxes (test)", "assigned to no object"] + [UNASSIGNED_NAMES[k] for k in UNASSIGNED_KINDS],
               [[family, u["kept"], u["unassigned"]] + [u[k] for k in UNASSIGNED_KINDS] for family, u in unassigned.items()])


def comparisons_table(comparisons: dict) -> str:
    """Every family's comparisons (``metrics["comparisons"]``): effect, interval, runs, verdict."""
    return _md(["family", "comparison", "effect", "95 % interval", "runs", "verdict"],
               [[family, COMPARISON_NAMES[k], f"{c['effect']:+.3f}", f"[{c['low']:+.3f}, {c['high']:+.3f}]", c["n"],
                 c["verdict"]] for family, cs in comparisons.items() for k, c in cs.items() if c is not None])


def rgbd_table(metrics: dict, families: list[str], rgbd_runs: int) -> str:
    """The RGB-D rows beside the RGB runs of the same seeds, and RGB-D − RGB."""
    rows = [[family, f"{MODEL_NAMES[kind]}, RGB-D", f"{np.mean(m['test_pred_boxes']):.3f}",
             f"{np.mean(metrics['f1'][family][kind]['test_pred_boxes'][:rgbd_runs]):.3f}",
             f"{m['rgbd_minus_rgb']['pred']['effect']:+.3f}", f"{np.mean(m['test_gt_boxes']):.3f}",
             f"{m['rgbd_minus_rgb']['gt']['effect']:+.3f}", f"{np.mean(m['seconds']):.0f} s"]
            for family in families for kind in MODEL_KINDS for m in [metrics["rgbd"][family][kind]]]
    return _md(["family", "model", "F1, pred. boxes (RGB-D)", "same seeds, RGB", "RGB-D − RGB", "F1, GT boxes (RGB-D)",
                "RGB-D − RGB", "training time per run"], rows)


def ablation_tables(rows: dict, effects: dict) -> tuple[str, str]:
    """The ablation's variants sorted by validation F1 (which ranks; the test columns report), and
    its effects with their verdicts read as "helps" or "hurts"."""
    mean = lambda v: float(np.mean(v))
    variants = _md(["variant", "validation F1", "test F1", "test AP", "training time"],
                   [[k, f"{mean(v['val_gt_boxes']):.3f}", f"{mean(v['test_gt_boxes']):.3f}",
                     "—" if None in v["test_ap_gt_boxes"] else f"{mean(v['test_ap_gt_boxes']):.3f}",
                     f"{mean(v['seconds']):.0f} s"]
                    for k, v in sorted(rows.items(), key=lambda kv: -mean(kv[1]["val_gt_boxes"]))])
    reading = {"agrees": "helps", "differs": "hurts"}
    return variants, _md(["factor", "effect on F1", "interval", "seeds", "the factor"],
                         [[name, f"{c['effect']:+.3f}", f"[{c['low']:+.3f}, {c['high']:+.3f}]", c["n"],
                           reading.get(c["verdict"], c["verdict"])] for name, c in effects.items()])


def metric_rows(family: str, kind: str, boxes: str, s: dict) -> list:
    """One row of the table of the thesis's metric beside VMRN's."""
    th, vm = s["thesis"], s["vmrn"]
    return [family, MODEL_NAMES[kind], "detector" if boxes == "pred" else "ground truth", f"{th['precision']:.3f}",
            f"{th['recall']:.3f}", f"{th['f1']:.3f}", f"{typed_share(th['fp']):.2f} / {typed_share(th['fn']):.2f}",
            f"{vm['precision']:.3f}", f"{vm['recall']:.3f}", f"{vm['image_accuracy']:.3f}"]


def trivial_table(trivial: dict, coverage: dict, margin: float) -> str:
    """The trivial predictors, the perfect module on the detector's boxes and the B∩m coverage."""
    rows = []
    for family, t in trivial.items():
        o = t["pred"]["oracle"]
        rows.append([family, f"{t['gt']['all_positive']['f1']:.3f}", f"{t['pred']['all_positive']['f1']:.3f}",
                     f"{t['gt']['all_negative']['f1']:.3f}",
                     f"{o['f1']:.3f} ({o['recall']:.2f} / {o['precision']:.2f})", f"{coverage[family]:.3f}"])
    return _md(["family", "all-positive F1 (GT boxes, test)", "all-positive F1 (detector's boxes, test)",
                "all-negative F1", "perfect module on the detector's boxes: F1 (recall / precision)",
                f"share of edges with a defined B∩m (ε_m = {margin:g} px)"], rows)


TAG_NAMES = {"cycles": "in a 2-cycle", "occluded_boundary": "occluded boundary", "small_overlap": "small overlap",
             "related": "all related pairs"}


def difficulty_table(by_difficulty: dict) -> str:
    """F1 (recall / precision) per tag, family and predictor (``metrics["by_difficulty"]``)."""
    cell = lambda s: ("undefined (no tagged edge)" if s["f1"] is None
                      else f"{s['f1']:.3f} ({s['recall']:.2f} / {s['precision']:.2f})")
    families = list(next(iter(by_difficulty.values())))
    rows = [[family, TAG_NAMES[t], by_difficulty[t][family]["gn"]["tagged_edges"]]
            + [cell(by_difficulty[t][family][k]) for k in ("gn", "baseline", "all_positive")]
            for family in families for t in TAGS]
    return _md(["family", "tag", "tagged edges", "GN", "baseline", "all-positive"], rows)


def physical_table(physical: dict) -> str:
    """Both models against the occlusion and the lift label (``metrics["physical"]``)."""
    return _md(["family", "model", "scenes", "F1 against the occlusion label", "F1 against the lift label"],
               [[family, MODEL_NAMES[kind], p["scenes"], f"{p[f'{kind}_occlusion']['f1']:.3f}",
                 f"{p[f'{kind}_physical']['f1']:.3f}"] for family, p in physical.items() for kind in MODEL_KINDS])


def timing_table(timing: dict) -> str:
    """Pairs scored and time of one forward pass per object count (``metrics["inference_time_vs_n"]``)."""
    return _md(["visible objects", "GN: pairs scored / time", "baseline: pairs scored / time"],
               [[n] + [f"{timing['pairs'][k][i]} / {1e3 * timing['seconds'][k][i]:.1f} ms" for k in ("gn", "baseline")]
                for i, n in enumerate(timing["objects"])])


def bin_centres(edges: np.ndarray, image_size: int) -> np.ndarray:
    """Where to draw each visible-pixel bin on a log axis: the geometric middle of its edges (the
    first from 15 pixels at 256 x 256, the last at most four times its lower edge)."""
    return np.sqrt(np.maximum(edges[:-1], 15 * (image_size / 256) ** 2)
                   * np.minimum(edges[1:], 4 * np.maximum(edges[:-1], 1)))


def data_table(data: dict) -> str:
    """Each family's splits, objects and edges per scene (``metrics["data"]``)."""
    return _md(["family", "training scenes", "validation scenes", "test scenes", "objects per scene",
                "edges per scene", "share of ordered pairs that are edges"],
               [[f, d["train_scenes"], d["val_scenes"], d["test_scenes"], f"{d['objects_per_scene']:.1f}",
                 f"{d['edges_per_scene']:.1f}", f"{d['edge_density']:.3f}"] for f, d in data.items()])


def metric_table(comparison: dict) -> str:
    """The thesis's metric beside VMRN's, per family, model and kind of box (``metrics["metric_comparison"]``)."""
    return _md(["family", "model", "boxes", "precision (thesis)", "recall (thesis)", "F1 (thesis)",
                "share of FP / FN of types 2–4", "triplet precision (VMRN)", "triplet recall (VMRN)",
                "image accuracy (VMRN)"],
               [metric_rows(family, *key.split("_"), s) for family, m in comparison.items() for key, s in m.items()])


# --------------------------------------------------------------------------- the notebook's figures

FAMILY_COLOURS = {"bin": "pred", "table": "ours"}  # the palette's colours; any other source is muted
MODEL_COLOURS = {"gn": "pred", "baseline": "ours"}


def _family_colour(family: str) -> str:
    from ..style import PALETTE

    return PALETTE[FAMILY_COLOURS.get(family, "muted")]


def detector_figure(detectors: dict, by_visibility: dict, families: Sequence[str], image_size: int,
                    fragment_pixels: int):
    """Left: each detector's AP at IoU 0.5 on its held-out training scenes against its training time,
    per family (``detectors``: ``metrics["detector"]``). Right: the share of the validation scenes'
    objects a kept box finds, by visible pixels (``by_visibility``: its ``edges`` and, per family
    where known, :func:`recall_by_visibility`), with ``fragment_pixels`` (at 256 px) dotted."""
    import matplotlib.pyplot as plt

    from ..style import PALETTE

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for v, info in detectors.items():
        for family in families:
            points = [(c["seconds"], c[family]) for c in info["curve"] if family in c]
            ax.plot(*zip(*points) if points else ([], []), "o-" if v == "rgb" else "s--",
                    color=_family_colour(family), label=f"{family}, {input_name(v)}")
    ax.set(xlabel=f"training time (s, {detectors['rgb']['device']})", ylabel="AP at IoU 0.5 (held-out training scenes)",
           ylim=(0, 1))
    ax.legend(fontsize=8)
    edges = np.asarray(by_visibility["edges"])
    for family in (f for f in families if f in by_visibility):
        shown = [(c, r) for c, r in zip(bin_centres(edges, image_size), by_visibility[family]["recall"])
                 if r is not None]
        bx.plot(*zip(*shown), "o-", color=_family_colour(family), label=family)
    bx.axvline(fragment_pixels * (image_size / 256) ** 2, color=PALETTE["muted"], ls=":")
    bx.set(xscale="log", xlabel="visible pixels of the object", ylabel="share found by a kept box (validation)",
           ylim=(0, 1))
    bx.legend(fontsize=8)
    return fig


def detections_figure(data: dict, records: dict, families: Sequence[str]):
    """The first test scene of each family with its ground-truth boxes (solid) and the detector's
    kept boxes (dashed)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from ..style import PALETTE

    fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 5), squeeze=False)
    for ax, family in zip(axes[0], families):
        d, rec = data[family], records[family]["test"][0]
        ax.imshow(d["images"][d["test"]][0, :3].permute(1, 2, 0).numpy())
        for boxes, colour, line in ((rec.boxes.numpy(), PALETTE["gt"], "-"), (rec.pred_boxes, PALETTE["pred"], "--")):
            for x1, y1, x2, y2 in boxes:
                ax.add_patch(Rectangle((x1, y1), x2 - x1, y2 - y1, fill=False, lw=1.4, ls=line, color=colour))
        ax.set_title(f"{family}: {len(rec.boxes)} objects, {len(rec.pred_boxes)} boxes kept")
        ax.axis("off")
    axes[0][0].plot([], [], color=PALETTE["gt"], label="ground truth")
    axes[0][0].plot([], [], color=PALETTE["pred"], ls="--", label="detector")
    axes[0][0].legend(loc="lower left")
    return fig


def curves_figure(curves: dict, trivial: dict, families: Sequence[str], runs: int):
    """F1 along training of both models on each family (``curves``: ``metrics["curves"]``): the mean
    of the runs with the range between the lowest and highest shaded, and the all-positive
    predictor's F1 with ground-truth boxes (``trivial``: ``metrics["trivial"]``) as a grey line."""
    import matplotlib.pyplot as plt

    from ..style import PALETTE

    styles = {"train": "-", "val_pred_boxes": ":", "val_gt_boxes": "--"}
    names = {"train": "training", "val_pred_boxes": "validation (pred. boxes)", "val_gt_boxes": "validation (GT boxes)"}
    fig, axes = plt.subplots(1, len(families), figsize=(6.2 * len(families), 4.4), squeeze=False)
    for ax, family in zip(axes[0], families):
        for kind in MODEL_KINDS:
            x, colour = curves[family][kind][0]["iterations"], PALETTE[MODEL_COLOURS[kind]]
            for s in CURVE_SETS:
                y = np.array([c[s] for c in curves[family][kind]])
                ax.plot(x, y.mean(0), styles[s], color=colour, label=f"{MODEL_NAMES[kind]}, {names[s]}")
                ax.fill_between(x, y.min(0), y.max(0), color=colour, alpha=0.15, lw=0)
        ax.axhline(trivial[family]["gt"]["all_positive"]["f1"], color=PALETTE["muted"], lw=1)
        ax.set(title=f"{family} ({runs} runs)", ylabel="F1", ylim=(0, 1), xlabel="training iteration (batches of 4 scenes)")
    axes[0][0].legend(fontsize=8, loc="upper left")
    return fig


def timing_figure(timing: dict, device: str):
    """:func:`prediction_times` on log-log axes, with the fitted power laws."""
    import matplotlib.pyplot as plt

    from ..style import PALETTE

    fig, ax = plt.subplots(figsize=(6, 4))
    for kind in MODEL_KINDS:
        colour = PALETTE[MODEL_COLOURS[kind]]
        ax.loglog(timing["objects"], np.array(timing["seconds"][kind]) * 1e3, "o", color=colour, label=MODEL_NAMES[kind])
        if fit := timing["fit"][kind]:
            n = np.linspace(timing["fit_from_objects"], max(timing["objects"]), 50)
            ax.loglog(n, fit["a"] * n ** fit["k"] * 1e3, "-", color=colour, alpha=0.6, label=f"fit: ∝ n^{fit['k']:.2f}")
    ax.set(xlabel="visible objects n", ylabel=f"prediction time (ms, {device})")
    ax.legend()
    return fig

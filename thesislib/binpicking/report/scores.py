"""Notebook 03's numbers from its jobs' outputs (:mod:`thesislib.binpicking.pipeline`), no model run:
the data, the detector's scores, each run's metrics and the comparisons of the ground-truth-trained
models through :mod:`thesislib.stats`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import torch
from torchvision.ops import box_iou

from ...graphs.metrics import assign_vertices
from ...stats import compare, compare_f1
from ...training import parameter_count
from ..detection.detector import average_precision, drop_ignored
from ..pipeline import data_summary, fragments_in_test, records_of, run_scores  # noqa: F401 (data_summary: re-exported)
from ..relations.ablation import ablation_effects, ablation_metrics
from ..relations.arms import MODEL_KINDS, arm_name, make_model
from ..relations.protocol import CURVE_SETS
from ..relations.training import ceiling_counts, edge_box_coverage, trivial_scores


BOX_KINDS = ("pred", "gt")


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


@dataclass
class Detected:
    """What notebook 03's detector jobs give the relationship modules: ``records`` per detector
    variant (``"rgb"``, ``"rgbd"``) and family (:func:`~thesislib.binpicking.pipeline.records_of`),
    the test scenes' ``fragments`` per family (``None`` where a source does not know its objects'
    visible pixels), and ``info``, ``metrics["detector"]``: each detector's job info with its scores
    on each family's test scenes."""

    records: dict
    fragments: dict
    info: dict

    @property
    def has_visibility(self) -> bool:
        """Whether every family knows its objects' visible pixels (fragments are known)."""
        return all(f is not None for f in self.fragments.values())


def detector_results(outputs: Mapping[str, dict], families: Sequence[str], params: Mapping) -> Detected:
    """:class:`Detected` from the outputs of the detector jobs, ``{variant: output}``."""
    records = {v: {f: records_of(out, f) for f in families} for v, out in outputs.items()}
    info = {v: dict(out["info"]) for v, out in outputs.items()}
    fragments = {f: fragments_in_test(r, params["fragment_pixels"], params["image_size"])
                 for f, r in records["rgb"].items()}
    for v, detector in info.items():
        for f in families:
            detector[f] = detector_scores(records[v][f], detector["score_threshold"], fragments[f])
    return Detected(records, fragments, info)


def visibility_recall(records: Mapping[str, dict], image_size: int, known: bool) -> dict:
    """``metrics["detector_recall_by_visible_pixels"]``: the bins' edges and, where visible pixels are
    ``known``, each family's recall per bin."""
    edges = visibility_bins(image_size)
    return {"edges": edges.tolist()} | ({f: recall_by_visibility(r, edges) for f, r in records.items()} if known else {})


def trivial_and_coverage(records: Mapping[str, dict], params: Mapping) -> tuple[dict, dict]:
    """Per family, the trivial and perfect predictors' scores on the test scenes with both kinds of
    box (``metrics["trivial"]``), and the share of true edges whose B∩m box is not empty over every
    scene (``metrics["edge_box_coverage"]``)."""
    trivial, coverage = {}, {}
    for family, r in records.items():
        trivial[family] = {b: trivial_scores(r["test"], b) for b in ("gt", "pred")}
        coverage[family] = edge_box_coverage(make_model("gn", params["width"], params["margin"]),
                                             r["train"] + r["val"] + r["test"], params["image_size"])
    return trivial, coverage


def main_run_metrics(main, records: Mapping[str, dict], fragments: bool, gn_effects: dict,
                     ceiling_effects: dict) -> dict:
    """The main runs' metrics (:class:`~thesislib.binpicking.pipeline.ArmRuns` of the
    ground-truth-trained arms), each per family: ``f1``, ``test_counts``, ``curves``, ``seconds``
    (:func:`run_metrics`), ``read_from_cache`` and ``comparisons`` (:func:`family_comparisons`, with
    the claims' δ and Δ ``gn_effects`` and ``ceiling_effects``)."""
    out = {name: {} for name in ("f1", "test_counts", "curves", "seconds", "read_from_cache", "comparisons")}
    for family in main.scores:
        m = run_metrics(main.by_model(family, "scores"), main.by_model(family, "outputs"), fragments)
        for name in ("f1", "test_counts", "curves", "seconds"):
            out[name][family] = m[name]
        out["read_from_cache"][family] = main.by_model(family, "cached")
        out["comparisons"][family] = family_comparisons(m["test_counts"], m["f1"], records[family]["test"],
                                                        gn_effects, ceiling_effects)
    return out


def rgbd_results(runs, rgb_counts: Mapping[str, dict]) -> dict:
    """``metrics["rgbd"]``: per family and model, :func:`rgbd_metrics` of the RGB-D runs
    (:class:`~thesislib.binpicking.pipeline.ArmRuns`) beside the RGB runs' counts ``rgb_counts``
    (``metrics["test_counts"]``)."""
    return {family: {kind: rgbd_metrics(scores, runs.by_model(family, "outputs")[kind], rgb_counts[family][kind])
                     for kind, scores in runs.by_model(family, "scores").items()} for family in runs.scores}


def fold_metrics(outputs: Sequence[dict]) -> dict:
    """``metrics["fold_detectors"]``: each fold detector's job info, ``{"fold k": info}``."""
    return {f"fold {k}": dict(o["info"]) for k, o in enumerate(outputs)}


def ablation_results(outputs: Mapping, runs: int) -> tuple[dict, dict]:
    """The ablation's rows and effects (``metrics["ablation"]``, ``metrics["ablation_effects"]``) from
    its jobs' outputs by :func:`~thesislib.binpicking.pipeline.ablation_runs`' keys."""
    rows, counts = ablation_metrics({key: run_scores(out) for key, out in outputs.items()}, outputs, runs)
    return rows, ablation_effects(counts)


def parameter_counts(main, family: str, device) -> dict:
    """Trainable parameters of each model (its first run on ``family``)."""
    return {kind: parameter_count(main.model(family, arm_name(kind, "gt"), device)) for kind in MODEL_KINDS}

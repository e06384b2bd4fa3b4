"""How notebook 03 trains and scores a relationship module: trained on the training scenes (with
learning curves), its decision threshold chosen on the validation scenes, scored on the test scenes
that nothing is chosen on; and the simulated scenes as tensors."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from ...stats import f1_from_counts
from ..detection.detector import SCORE_THRESHOLDS
from .training import (SceneRecord, choose_threshold, edge_average_precision, edge_probabilities, evaluate,
                       fragment_free_counts, kept_detections, scene_counts, threshold_edges, train_relations,
                       with_detections)
from ..sources import load_simulated, to_tensors

CURVE_SETS = ("train", "val_pred_boxes", "val_gt_boxes")


def load_scenes(root, family: str, n_scenes: int, image_size: int, seed: int, workers: int,
                physical: bool = False, depth: bool = False) -> tuple[torch.Tensor, list[dict]]:
    """The simulated data set of ``family`` (made if missing, else read from its cache) as
    :func:`~thesislib.binpicking.sources.to_tensors` gives it: uint8 images ``(N, 3, S, S)``
    (``(N, 4, S, S)`` with ``depth``) and the labels of each scene (no masks)."""
    return to_tensors(load_simulated(root, family, n_scenes, image_size, seed, workers, physical), image_size, depth)


def train_with_curves(model, train: Sequence[SceneRecord], val: Sequence[SceneRecord], image_size: int,
                      iterations: int, checkpoints: int, seed: int, imbalance: str, n_track: int | None = None,
                      progress: bool = True, device=None, resume=None) -> dict:
    """Train ``model`` (ground-truth boxes) and record F1 at ``checkpoints`` evenly spaced iteration
    counts (and at 0) on the first ``n_track`` training scenes (default: as many as ``val``) with
    ground-truth boxes, and on ``val`` with the detector's and with ground-truth boxes; ``resume``
    as :func:`~thesislib.binpicking.relations.training.train_relations` takes it."""
    torch.manual_seed(seed)
    track = list(train[: n_track or len(val)])
    sets = {"train": (track, "gt"), "val_pred_boxes": (val, "pred"), "val_gt_boxes": (val, "gt")}
    marks = sorted({0, *np.linspace(0, iterations, checkpoints + 1).round().astype(int).tolist()})
    history = train_relations(model, train, image_size, iterations, seed=seed, imbalance=imbalance,
                              checkpoints=marks, on_checkpoint=lambda m: evaluate(m, sets, image_size),
                              progress=progress, device=device, resume=resume)
    curves = {"iterations": history["checkpoints"],
              **{name: [e[name] for e in history["evaluations"]] for name in CURVE_SETS}}
    return {"curves": curves, "final": {name: curves[name][-1] for name in CURVE_SETS},
            "seconds": history["seconds"], "pos_weight": history["pos_weight"], "loss": history["loss"]}


def held_out_scores(model, val: Sequence[SceneRecord], test: Sequence[SceneRecord], image_size: int,
                    boxes: str) -> dict:
    """The decision threshold of ``model`` chosen on ``val`` (the highest validation F1 with
    ``boxes``), then on ``test``, which nothing is chosen on: F1 at that threshold, the per-scene
    ``counts`` ``(scenes, 3)`` of tp, fp, fn (for :func:`thesislib.stats.compare_f1`) and, with
    ground-truth boxes, the threshold-free average precision of the directed edges (``None`` when
    the test scenes hold no edge to find)."""
    threshold, val_f1 = choose_threshold(val, edge_probabilities(model, val, image_size, boxes), boxes)
    probabilities = edge_probabilities(model, test, image_size, boxes)
    out = {"threshold": threshold, "val_f1": val_f1, **scores_at(test, probabilities, threshold, boxes)}
    if boxes == "gt":  # undefined (None) when the test scenes hold no true edge
        out["test_ap"] = edge_average_precision(test, probabilities) if any(len(r.edges) for r in test) else None
    return out


def scores_at(test: Sequence[SceneRecord], probabilities, threshold: float, boxes: str) -> dict:
    """``test_f1`` (the data set's F1) and the per-scene ``counts`` ``(scenes, 3)`` of tp, fp, fn at
    ``threshold``, from :func:`~thesislib.binpicking.relations.training.edge_probabilities`."""
    counts = scene_counts(test, threshold_edges(probabilities, threshold), boxes)
    return {"test_f1": float(f1_from_counts(counts[None])[0]), "counts": counts}


def fragment_free_scores(model, test: Sequence[SceneRecord], image_size: int, threshold: float,
                         fragments: Sequence[np.ndarray]) -> dict:
    """:func:`scores_at` of ``model``'s predictions on the detector's boxes, scored without the
    ``fragments`` (:func:`~thesislib.binpicking.relations.training.fragment_free_counts`)."""
    counts = fragment_free_counts(test, edge_probabilities(model, test, image_size, "pred"), threshold, fragments)
    return {"test_f1": float(f1_from_counts(counts[None])[0]), "counts": counts}


# --------------------------------------------------------------------------- the threshold chosen for the graph

GRAPH_THRESHOLDS = SCORE_THRESHOLDS[1::2]  # 0.1, 0.2, ..., 0.9: every other detector score threshold


def graph_grid(box_f1_threshold: float | None = None) -> list[float]:
    """The detector score thresholds among which the graph's is chosen: every other one of the
    detector's :data:`~thesislib.binpicking.detection.detector.SCORE_THRESHOLDS` (0.1, 0.2, ..., 0.9,
    nine instead of nineteen: each costs a pass of every run over the validation scenes) and the
    box-F1 rule's threshold, so that the end-to-end choice is never worse on validation than it."""
    grid = {round(float(t), 6) for t in GRAPH_THRESHOLDS}
    if box_f1_threshold is not None:
        grid.add(round(float(box_f1_threshold), 6))
    return sorted(grid)


def validation_sweep(model, val: Sequence[SceneRecord], detections, image_size: int,
                     grid: Sequence[float]) -> dict:
    """One trained model's end-to-end F1 on the validation scenes at each detector score threshold of
    ``grid``: the records ``val`` with the detector's boxes kept from that threshold out of
    ``detections`` (the ``(boxes, scores)`` of each validation scene), the model's edge threshold
    chosen there by the same rule as :func:`held_out_scores` (so each value is the ``val_f1`` that a
    run scored at that detector threshold would record): ``{"val_f1": [...], "edge_threshold":
    [...]}``, one per threshold of ``grid``. Two thresholds that keep the same boxes in every scene
    give the same value, computed once."""
    out, seen = {"val_f1": [], "edge_threshold": []}, {}
    for t in grid:
        kept = tuple(len(b) for b in kept_detections(detections, t))  # the kept sets are nested: counts name them
        if kept not in seen:
            records = with_detections(val, detections, t)
            seen[kept] = choose_threshold(records, edge_probabilities(model, records, image_size, "pred"), "pred")
        edge, f1 = seen[kept]
        out["val_f1"].append(float(f1))
        out["edge_threshold"].append(float(edge))
    return out


def choose_graph_threshold(grid: Sequence[float], val_f1, reference: float | None = None) -> dict:
    """The detector score threshold from which the relationship modules receive the detector's boxes,
    chosen by end-to-end relationship F1 on validation scenes: ``val_f1`` holds each run's validation
    F1 with the detector's boxes at each threshold of ``grid`` (``(runs, thresholds)``, or one row);
    a threshold's score is the mean over the runs, and the highest wins; ties (equal to 1e-12) go to
    the threshold nearest ``reference`` (the box-F1 rule's threshold), then to the lower one.
    Returns ``threshold``, its ``index`` in ``grid``, its mean ``val_f1`` and ``val_f1_by_threshold``
    (the mean of each threshold). A run's value that is not finite counts as the worst."""
    grid = [float(t) for t in grid]
    f1 = np.asarray(val_f1, dtype=float)
    f1 = f1[None] if f1.ndim == 1 else f1
    if f1.ndim != 2 or f1.shape[1] != len(grid) or not len(grid) or not len(f1):
        raise ValueError(f"val_f1 must have shape (runs, {len(grid)}) with at least one run and threshold, "
                         f"got {np.shape(val_f1)}")
    mean = np.where(np.isfinite(f1), f1, -np.inf).mean(0)
    near = (lambda t: abs(t - reference)) if reference is not None else (lambda t: 0.0)
    best = min(range(len(grid)), key=lambda k: (-round(float(mean[k]), 12), near(grid[k]), grid[k]))
    return {"threshold": grid[best], "index": int(best), "val_f1": float(mean[best]),
            "val_f1_by_threshold": [float(m) for m in mean]}

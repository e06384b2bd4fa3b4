"""The pieces of notebook 03's experiment: models by name, the 2^3 ablation, training with curves,
and the data as tensors (so the notebook holds calls and plots only)."""

from __future__ import annotations

import itertools
from typing import Sequence

import numpy as np
import torch

from ...stats import Comparison, compare_f1, f1_from_counts
from .models import GraphNetwork, VmrnBaseline
from .training import (SceneRecord, choose_threshold, edge_average_precision, edge_probabilities, evaluate,
                       fragment_free_counts, scene_counts, threshold_edges, train_relations)
from ..sources import load_simulated, to_tensors

MODEL_KINDS = ("baseline", "gn")
CURVE_SETS = ("train", "val_pred_boxes", "val_gt_boxes")
# (edge box, box embeddings, message passing): the thesis's recommended ablation, Section 3.6
ABLATION = tuple(itertools.product(("intersection", "union"), (True, False), (True, False)))
FACTORS = ("edge box B∩m (vs B∪)", "box embeddings", "message passing")


def arm_name(kind: str, training: str) -> str:
    """An arm of notebook 03's end-to-end comparison: ``"<model>/<training boxes>"``, e.g. ``"gn/detections"``."""
    return f"{kind}/{training}"


def ablation_key(edge_box: str, embeddings: bool, message_passing: bool) -> str:
    """``"B∩m+emb+mp"``-style names: the edge box, then ``emb`` / ``no-emb``, ``mp`` / ``no-mp``."""
    return "+".join(("B∩m" if edge_box == "intersection" else "B∪", "emb" if embeddings else "no-emb",
                     "mp" if message_passing else "no-mp"))


def make_model(kind: str, width: int, margin: float, in_channels: int = 256, edge_box: str = "intersection",
               embeddings: bool = True, message_passing: bool = True, pairs: str | None = None):
    """``"baseline"`` (VMRN-like) or ``"gn"`` (the graph network, with the ablation's switches and
    its set of scored pairs, see :class:`~thesislib.binpicking.relations.models.GraphNetwork`)."""
    if kind == "baseline":
        return VmrnBaseline(in_channels=in_channels, width=width)
    if kind == "gn":
        return GraphNetwork(in_channels=in_channels, width=width, margin=margin, edge_box=edge_box,
                            embeddings=embeddings, message_passing=message_passing, pairs=pairs)
    raise ValueError(f"kind must be one of {', '.join(MODEL_KINDS)}; got {kind!r}")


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


def main_effects(counts: dict[str, np.ndarray], confidence: float = 0.95) -> dict[str, Comparison]:
    """The three main effects of the 2^3 ablation from the per-scene counts of each variant,
    ``{ablation_key: (seeds, scenes, 3)}``: for each factor, the four variants with it on against
    the four with it off (the same other factors, the same seeds), each arm's score the mean of its
    variants' data-set F1s, so the effect is the factor's effect averaged over the other two.
    ``confidence``: each interval's level (the three effects are one family: Bonferroni)."""
    effects = {}
    for f, name in enumerate(FACTORS):
        on = [v for v in ABLATION if v[f] == ("intersection" if f == 0 else True)]
        flip = lambda v: tuple((("union" if x == "intersection" else "intersection") if f == 0 else not x) if i == f else x
                               for i, x in enumerate(v))
        arm = lambda variants: np.stack([counts[ablation_key(*v)] for v in variants], axis=2)
        effects[name] = compare_f1(arm(on), arm([flip(v) for v in on]), confidence=confidence)
    return effects

"""Trained relationship modules run on scenes (notebook 03): where their edges go wrong, both
metrics of their predictions, their scores by difficulty tag and against the lift label, and their
prediction times."""

from __future__ import annotations

from typing import Mapping

import torch

from ..detection.detector import feature_maps
from .arms import MODEL_KINDS, arm_name
from .models import ordered_pairs
from .training import (difficulty_scores, fit_power_law, make_records, oracle_edges, predict_edges, score,
                       time_prediction)


TAGS = ("cycles", "occluded_boundary", "small_overlap", "related")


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


# --------------------------------------------------------------------------- notebook 03's trained arms

def arm_error_types(main, trained, records: Mapping[str, dict], image_size: int, device) -> dict:
    """``metrics["error_types"]``: per family, :func:`error_types` of the first run of the GN trained on
    ground truth and, where it ran, of the GN trained on detections (``main``, ``trained``:
    :class:`~thesislib.binpicking.pipeline.ArmRuns`), on the test scenes with the detector's boxes."""
    out = {}
    for family in main.scores:
        chosen = {"GN, ground truth": (main.model(family, "gn/gt", device), main.threshold(family, "gn/gt", "pred"))}
        if trained.has(family, "gn/detections"):
            chosen["GN, detections"] = (trained.model(family, "gn/detections", device),
                                        trained.threshold(family, "gn/detections", "pred"))
        out[family] = error_types(chosen, records[family]["test"], image_size)
    return out


def _first_models(main, family: str, device) -> dict:
    return {kind: main.model(family, arm_name(kind, "gt"), device) for kind in MODEL_KINDS}


def _thresholds(main, family: str, boxes: str) -> dict:
    return {kind: main.threshold(family, arm_name(kind, "gt"), boxes) for kind in MODEL_KINDS}


def metric_comparisons(main, records: Mapping[str, dict], image_size: int, device) -> dict:
    """``metrics["metric_comparison"]``: per family, :func:`metric_comparison` of each model's first run
    with each kind of box (``"<model>_<boxes>"``), at the threshold chosen on validation."""
    out = {}
    for family in main.scores:
        models = _first_models(main, family, device)
        out[family] = {f"{kind}_{boxes}": metric_comparison(models[kind], records[family]["test"], image_size,
                                                            main.threshold(family, arm_name(kind, "gt"), boxes), boxes)
                       for kind in MODEL_KINDS for boxes in ("pred", "gt")}
    return out


def difficulty_by_tag(main, records: Mapping[str, dict], image_size: int, device) -> dict:
    """``metrics["by_difficulty"]``: per tag of :data:`TAGS` and family, :func:`difficulty` of each
    model's first run (ground-truth boxes, its threshold)."""
    out = {t: {} for t in TAGS}
    for family in main.scores:
        scored = difficulty(_first_models(main, family, device), records[family]["test"], image_size,
                            _thresholds(main, family, "gt"))
        for t in TAGS:
            out[t][family] = scored[t]
    return out


def lift_label_scores(detector, main, params: Mapping, data_dir, device) -> dict:
    """``metrics["physical"]``: per family, :func:`physical_scores` of each model's first run on
    ``n_physical`` held-out simulated scenes (data seed ``seed + 1``) labelled by lifting each object."""
    from .protocol import load_scenes

    out = {}
    for family in main.scores:
        images, labels = load_scenes(data_dir, family, params["n_physical"], params["image_size"], params["seed"] + 1,
                                     params["workers"], physical=True)
        out[family] = physical_scores(detector, _first_models(main, family, device), images, labels,
                                      params["image_size"], _thresholds(main, family, "gt"))
    return out


def timed_predictions(detector, main, params: Mapping, simulated: bool, device) -> dict:
    """``metrics["inference_time_vs_n"]``: :func:`prediction_times` of each model's first run on
    ``ablation_family`` over simulated scenes of ``timing_objects`` objects (a bin for a real source)."""
    from ...arguments import parse_counts
    from ..sim.scenes import SceneConfig, simulate_scene

    family = params["ablation_family"]
    config = SceneConfig(family=family if simulated else "bin", image_size=params["image_size"])
    scenes = [simulate_scene(params["seed"] * 1_000_000 + 900_000 + n, n_objects=n, config=config)
              for n in parse_counts(params["timing_objects"])]
    return prediction_times(detector, _first_models(main, family, device), scenes, params["image_size"])

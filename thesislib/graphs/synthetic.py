"""Synthetic scenes and a synthetic detector, to study the metrics apart from any model.

:func:`random_scene` lays out boxes and gives overlapping pairs obstruction relations (2-cycles
included); :func:`imperfect_detector` plays a detector that misses objects with probability
``miss_rate``, invents ``hallucination_rate`` extra objects per real one, jitters the boxes, and
a relationship classifier that is perfect on real objects except for ``edge_error`` flips while
it makes random claims about invented ones.
"""

from __future__ import annotations

import numpy as np

from ..arguments import number


def _check_rate(name: str, value: float) -> float:
    return number(name, value, low=0.0, high=1.0)


def _overlapping_pairs(boxes: np.ndarray) -> np.ndarray:
    """Ordered index pairs ``a < b`` whose boxes intersect with positive area."""
    x1 = np.maximum(boxes[:, None, 0], boxes[None, :, 0])
    y1 = np.maximum(boxes[:, None, 1], boxes[None, :, 1])
    x2 = np.minimum(boxes[:, None, 2], boxes[None, :, 2])
    y2 = np.minimum(boxes[:, None, 3], boxes[None, :, 3])
    inter = (x2 > x1) & (y2 > y1)
    return np.argwhere(np.triu(inter, 1))


def random_boxes(rng: np.random.Generator, n: int, image_size: float = 256.0) -> np.ndarray:
    """``n`` boxes with sides between 10 % and 35 % of the image, inside the image."""
    if n < 0:
        raise ValueError(f"n must be non-negative, got {n}")
    size = rng.uniform(0.10, 0.35, size=(n, 2)) * image_size
    low = rng.uniform(0.0, 1.0, size=(n, 2)) * (image_size - size)
    return np.concatenate([low, low + size], axis=1)


def random_relations(rng: np.random.Generator, boxes: np.ndarray, p_edge: float = 0.7,
                     p_two_cycle: float = 0.1) -> np.ndarray:
    """Edges between overlapping boxes: each overlapping pair is related with probability
    ``p_edge``; a related pair obstructs both ways with probability ``p_two_cycle``, else one
    way chosen at random."""
    _check_rate("p_edge", p_edge)
    _check_rate("p_two_cycle", p_two_cycle)
    edges = []
    for a, b in _overlapping_pairs(boxes).tolist():
        if rng.random() >= p_edge:
            continue
        if rng.random() < p_two_cycle:
            edges += [(a, b), (b, a)]
        else:
            edges.append((a, b) if rng.random() < 0.5 else (b, a))
    return np.asarray(edges, dtype=np.int64).reshape(-1, 2)


def random_scene(rng: np.random.Generator, n_objects: int, image_size: float = 256.0,
                 p_edge: float = 0.7, p_two_cycle: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Boxes ``(n, 4)`` and obstruction edges ``(E, 2)`` of a random scene."""
    boxes = random_boxes(rng, n_objects, image_size)
    return boxes, random_relations(rng, boxes, p_edge, p_two_cycle)


def imperfect_detector(rng: np.random.Generator, gt_boxes: np.ndarray, gt_edges: np.ndarray,
                       miss_rate: float = 0.0, hallucination_rate: float = 0.0, jitter: float = 0.05,
                       edge_error: float = 0.0, image_size: float = 256.0) -> tuple[np.ndarray, np.ndarray]:
    """Predicted boxes and edges of a simulated detector + relationship classifier.

    Each real object is missed with probability ``miss_rate``; a Binomial(n, ``hallucination_rate``)
    number of invented boxes is added; kept boxes move by up to ``jitter`` times their size (small
    enough to keep IoU above 0.5 for ``jitter <= 0.1``). On kept objects the classifier reproduces
    the ground truth, flipping each ordered pair with probability ``edge_error``; between an
    invented box and any box it overlaps it claims an obstruction with probability 1/2. The
    output is shuffled, as a detector's order carries no meaning.
    """
    _check_rate("miss_rate", miss_rate)
    _check_rate("hallucination_rate", hallucination_rate)
    _check_rate("edge_error", edge_error)
    if not 0.0 <= jitter <= 0.5:
        raise ValueError(f"jitter must be in [0, 0.5], got {jitter!r}")
    n = len(gt_boxes)
    kept = np.flatnonzero(rng.random(n) >= miss_rate)
    size = np.concatenate([gt_boxes[kept, 2:] - gt_boxes[kept, :2]] * 2, axis=1)
    boxes = gt_boxes[kept] + rng.uniform(-jitter, jitter, size=(len(kept), 4)) * size
    boxes[:, 2:] = np.maximum(boxes[:, 2:], boxes[:, :2])
    n_fake = rng.binomial(n, hallucination_rate) if n else 0
    boxes = np.concatenate([boxes, random_boxes(rng, n_fake, image_size)])
    m = len(boxes)

    adj = np.zeros((m, m), dtype=bool)
    gt_adj = np.zeros((n, n), dtype=bool)
    if len(gt_edges):
        gt_adj[gt_edges[:, 0], gt_edges[:, 1]] = True
    k = len(kept)
    adj[:k, :k] = gt_adj[np.ix_(kept, kept)]
    flips = rng.random((k, k)) < edge_error
    np.fill_diagonal(flips, False)
    adj[:k, :k] ^= flips
    for a, b in _overlapping_pairs(boxes).tolist():
        if b >= k:  # a pair involving an invented box (b > a, so b is the invented one if any)
            adj[a, b] = rng.random() < 0.5
            adj[b, a] = rng.random() < 0.5
    perm = rng.permutation(m)
    return boxes[perm], np.argwhere(adj[np.ix_(perm, perm)]).astype(np.int64).reshape(-1, 2)


def detector_sweep(seed: int, rates, vary: str, n_scenes: int, n_objects: int, *, miss_rate: float = 0.0,
                   hallucination_rate: float = 0.0, edge_error: float = 0.0, iou_threshold: float = 0.5,
                   progress: bool = True) -> dict:
    """Score :func:`imperfect_detector` on ``n_scenes`` random scenes per rate, varying one rate.

    ``vary`` is ``"miss_rate"`` or ``"hallucination_rate"``; the other rate stays as given.
    Returns, per rate, the thesis's precision/recall/F1 (from summed counts), its FP/FN counts
    by type, and VMRN's triplet recall/precision and image accuracy on the same predictions.
    Scene ``s`` of rate ``r`` is drawn from the seed ``(seed, r, s)``, so results do not depend on
    the other rates swept.
    """
    from tqdm import tqdm

    from .metrics import edge_confusion, vmrn_confusion

    if vary not in ("miss_rate", "hallucination_rate"):
        raise ValueError(f"vary must be 'miss_rate' or 'hallucination_rate', got {vary!r}")
    out = {"rates": [], "thesis": {"precision": [], "recall": [], "f1": []},
           "fp_types": {str(k): [] for k in range(1, 5)}, "fn_types": {str(k): [] for k in range(1, 5)},
           "vmrn": {"recall": [], "precision": [], "image_accuracy": []}}
    for r_index, rate in enumerate(tqdm(list(rates), desc=f"sweeping {vary}", disable=None if progress else True)):
        rates_now = {"miss_rate": miss_rate, "hallucination_rate": hallucination_rate, vary: float(rate)}
        total, vmrn = 0, 0
        for s in range(n_scenes):
            rng = np.random.default_rng([seed, r_index, s])
            gt_boxes, gt_edges = random_scene(rng, n_objects)
            pb, pe = imperfect_detector(rng, gt_boxes, gt_edges, edge_error=edge_error, **rates_now)
            total = total + edge_confusion(gt_boxes, gt_edges, pb, pe, iou_threshold)
            vmrn = vmrn + vmrn_confusion(gt_boxes, gt_edges, pb, pe, iou_threshold)
        out["rates"].append(float(rate))
        for key, value in total.scores().items():
            out["thesis"][key].append(value)
        for k in range(1, 5):
            out["fp_types"][str(k)].append(total.fp[k])
            out["fn_types"][str(k)].append(total.fn[k])
        out["vmrn"]["recall"].append(vmrn.recall)
        out["vmrn"]["precision"].append(vmrn.precision)
        out["vmrn"]["image_accuracy"].append(vmrn.image_accuracy)
    return out
